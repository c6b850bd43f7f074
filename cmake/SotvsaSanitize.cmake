# Sanitized builds (SOTVSA_SANITIZE=address,undefined or thread): the flags go on every
# target of the tree, plugins included, because a plugin and the process that loads it
# must agree on the allocator (ASan changes Eigen's aligned-allocation scheme, and the
# plugin loader refuses a mismatch) and TSan only sees what is instrumented.
# UB stops the program (-fno-sanitize-recover), so a test with UB fails rather than
# printing a warning nobody reads.
# SOTVSA_FUZZ: libFuzzer targets (tests/fuzz), so clang, and ASan+UBSan by default; every
# library is built with the fuzzer's coverage instrumentation (-fsanitize=fuzzer-no-link),
# the fuzz programs link libFuzzer itself.
if(SOTVSA_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SOTVSA_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14 "
      "(Debian packages clang-14 and libclang-rt-14-dev; scripts/bootstrap.sh fuzz installs them)")
  endif()
  if(SOTVSA_SANITIZE STREQUAL "")
    set(SOTVSA_SANITIZE "address,undefined")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(SOTVSA_SANITIZE STREQUAL "")
  return()
endif()
if(NOT SOTVSA_SANITIZE MATCHES "^(address|undefined|address,undefined|undefined,address|thread)$")
  message(FATAL_ERROR "SOTVSA_SANITIZE=${SOTVSA_SANITIZE}: use address,undefined or thread "
    "(ASan and TSan cannot be combined)")
endif()
set(SOTVSA_SANITIZE_FLAGS -fsanitize=${SOTVSA_SANITIZE} -fno-omit-frame-pointer)
if(SOTVSA_SANITIZE MATCHES "undefined")
  list(APPEND SOTVSA_SANITIZE_FLAGS -fno-sanitize-recover=undefined)
endif()
add_compile_options(${SOTVSA_SANITIZE_FLAGS})
add_link_options(${SOTVSA_SANITIZE_FLAGS})
# The same flags as one string, for what builds outside this CMake tree (the out-of-tree
# plugin test).
list(JOIN SOTVSA_SANITIZE_FLAGS " " SOTVSA_SANITIZE_FLAGS_STRING)
message(STATUS "sanitizers: ${SOTVSA_SANITIZE_FLAGS_STRING}")
