// A shared library that is not a plugin: no sotvsa_plugin_info symbol.
extern "C" __attribute__((visibility("default"))) int kt_not_a_plugin() { return 7; }
