// The smallest useful plugin: one entity class, Deadband, that zeroes small values.
//   out[i] = 0 if |u[i]| < width, else u[i] - sign(u[i]) * width
#include <sotvsa/kernel/entity.hpp>
#include <sotvsa/kernel/plugin.hpp>

#include <cmath>

namespace {

class Deadband final : public sotvsa::Entity {
public:
  Deadband(sotvsa::Graph& g, std::string name) : Entity(g, std::move(name), "Deadband", "zero inside +-width") {
    add_parameter("width", width_, "half-width of the dead band", [](const double& w) {
      if (w < 0) throw sotvsa::Error("width must be >= 0", "Deadband.width");
    });
  }

private:
  double width_ = 0.1;
  sotvsa::Input<Eigen::VectorXd>& u_ = add_input<Eigen::VectorXd>("u", "input");
  sotvsa::Output<Eigen::VectorXd>& out_ =
      add_output<Eigen::VectorXd>("out", "u with its dead band removed", [this](Eigen::VectorXd& out, sotvsa::Tick t) {
        const Eigen::VectorXd& u = u_(t);
        out = u.unaryExpr([w = width_](double x) { return std::abs(x) < w ? 0.0 : x - std::copysign(w, x); });
      });
};

}  // namespace

SOTVSA_PLUGIN("example", "an example plugin built outside the tree: Deadband") {
  factory.add<Deadband>("Deadband", "zero inside +-width, shifted outside");
}
