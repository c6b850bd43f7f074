// Graphviz export and the per-entity profile.
#include "sotvsa/kernel/graph.hpp"

#include <algorithm>
#include <cstdio>
#include <sstream>

namespace sotvsa {

namespace {
std::string node_id(const SignalBase& s) {
  std::string id = "\"";
  id += s.path();
  id += '"';
  return id;
}
}  // namespace

std::string Graph::to_dot() const {
  std::ostringstream os;
  os << "digraph sotvsa {\n  rankdir=LR;\n  node [shape=box, fontsize=10];\n";
  auto entity_cluster = [&](const Entity& e, const std::string& indent) {
    const bool boundary = dynamic_cast<const BoundaryBase*>(&e) != nullptr;
    os << indent << "subgraph \"cluster_" << e.name() << "\" {\n" << indent << "  label=\"" << e.name() << " : "
       << e.class_name() << "\";\n";
    if (boundary) os << indent << "  style=filled; fillcolor=\"#fff2cc\";\n";
    for (const auto& s : e.signals()) {
      const bool sink = std::find(sinks_.begin(), sinks_.end(), s.get()) != sinks_.end();
      os << indent << "  " << node_id(*s) << " [label=\"" << s->name() << "\\n" << s->describe_type() << "\""
         << (s->is_input() ? ", shape=ellipse" : "") << (sink ? ", style=bold" : "") << "];\n";
    }
    // dependencies inside the entity
    for (const auto& s : e.signals()) {
      if (s->is_input()) continue;
      for (const InputBase* in : static_cast<const OutputBase&>(*s).dependencies())
        os << indent << "  " << node_id(*in) << " -> " << node_id(*s) << " [style=dashed, arrowsize=0.5];\n";
    }
    os << indent << "}\n";
  };
  // Rate groups other than the base one are clusters around their entities; boundaries
  // stand between them (filled).
  for (const auto& grp : groups_) {
    const bool outer = !grp->is_base();
    if (outer)
      os << "  subgraph \"cluster_group_" << grp->name() << "\" {\n    label=\"group " << grp->name() << " (every "
         << grp->period() << " ticks, latency " << grp->latency() << ")\";\n    style=dashed; color=blue;\n";
    for (const auto& e : entities_)
      if (e->group_ == grp.get()) entity_cluster(*e, outer ? "    " : "  ");
    if (outer) os << "  }\n";
  }
  for (const auto& e : entities_)
    for (const auto& s : e->signals()) {
      if (!s->is_input()) continue;
      const auto& in = static_cast<const InputBase&>(*s);
      if (in.source()) os << "  " << node_id(*in.source()) << " -> " << node_id(in) << ";\n";
      else if (in.has_constant())
        os << "  \"const " << in.path() << "\" [shape=plaintext, label=\"const\"];\n  \"const " << in.path()
           << "\" -> " << node_id(in) << ";\n";
    }
  os << "}\n";
  return os.str();
}

std::string Graph::profile_report() const {
  std::vector<const Entity*> sorted;
  for (const auto& e : entities_) sorted.push_back(e.get());
  std::sort(sorted.begin(), sorted.end(), [](auto* a, auto* b) { return a->profile_ns() > b->profile_ns(); });
  std::ostringstream os;
  std::int64_t total = 0;
  for (auto* e : sorted) total += e->profile_ns();
  char line[256];
  std::snprintf(line, sizeof line, "%-24s %-18s %12s %13s %10s %7s\n", "entity", "class", "computes",
                "sample/commit", "us total", "share");
  os << line;
  for (auto* e : sorted) {
    std::snprintf(line, sizeof line, "%-24s %-18s %12lld %13lld %10.1f %6.1f%%\n", e->name().c_str(),
                  e->class_name().c_str(), static_cast<long long>(e->profile_computes()),
                  static_cast<long long>(e->profile_state_calls()), e->profile_ns() / 1e3,
                  total ? 100.0 * static_cast<double>(e->profile_ns()) / static_cast<double>(total) : 0.0);
    os << line;
  }
  return os.str();
}

void Graph::reset_profile() {
  for (auto& e : entities_) e->reset_profile();
}

}  // namespace sotvsa
