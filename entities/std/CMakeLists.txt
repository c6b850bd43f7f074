# The "std" plugin: generic entities every scenario needs (constants, vector math,
# unit delays, reference generators of time, a sequencer of phases).
sotvsa_add_plugin(std SOURCES
  plugin.cpp
  vector_math.cpp
  delays.cpp
  holds.cpp
  generators.cpp
  sequencer.cpp)
