// A tiny well-formed plugin for the loader tests: one class, KtAnswer, out = 42.
#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/plugin.hpp"

namespace {
class KtAnswer final : public sotvsa::Entity {
public:
  KtAnswer(sotvsa::Graph& g, std::string name) : Entity(g, std::move(name), "KtAnswer", "out = 42") {
    out_.depends_on({});
  }

private:
  sotvsa::Output<double>& out_ =
      add_output<double>("out", "the answer", [](double& y, sotvsa::Tick) { y = 42.0; });
};
}  // namespace

SOTVSA_PLUGIN("kt_good", "test plugin: one class, KtAnswer") { factory.add<KtAnswer>("KtAnswer", "out = 42"); }
