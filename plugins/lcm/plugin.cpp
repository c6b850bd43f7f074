// The lcm plugin: load_plugin("lcm") registers the streaming entities.
#include "lcm_entities.hpp"

#include "sotvsa/kernel/plugin.hpp"

SOTVSA_PLUGIN("lcm", "LCM streaming: LcmPublisher, LcmSubscriber (and matrix / joint variants), LcmLogger, "
                     "LcmLogPlayer") {
  sotvsa::lcm::register_publisher(factory);
  sotvsa::lcm::register_logger(factory);
  sotvsa::lcm::register_subscribers(factory);
  sotvsa::lcm::register_log_player(factory);
}
