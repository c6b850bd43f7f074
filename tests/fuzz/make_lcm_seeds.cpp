// Writes the seed corpus of fuzz_lcm_messages into the folder given: one valid message of
// each sotvsa type at the subscribers' sizes, and the broken ones the validation test
// uses (truncated, a corrupt length, another size, non-finite and out-of-bounds values).
// Run once when the types change; the files are committed (tests/fuzz/corpus/).
#include "sotvsa/graph_status_t.hpp"
#include "sotvsa/joint_references_t.hpp"
#include "sotvsa/joint_state_t.hpp"
#include "sotvsa/matrix_t.hpp"
#include "sotvsa/robot_state_t.hpp"
#include "sotvsa/vector_t.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

namespace {
std::string g_dir;

template <class Msg>
std::vector<std::uint8_t> encode(const Msg& m) {
  std::vector<std::uint8_t> b(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}
void write(const std::string& name, const std::vector<std::uint8_t>& bytes) {
  const std::string path = g_dir + "/" + name;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) {
    std::perror(path.c_str());
    std::exit(1);
  }
  std::fwrite(bytes.data(), 1, bytes.size(), f);
  std::fclose(f);
}
sotvsa::vector_t vector_of(std::vector<double> values) {
  sotvsa::vector_t v{};
  v.tick = 7;
  v.name = "seed";
  v.n = static_cast<std::int32_t>(values.size());
  v.data = std::move(values);
  return v;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s <corpus folder>\n", argv[0]);
    return 2;
  }
  g_dir = argv[1];
  const double nan = std::numeric_limits<double>::quiet_NaN();
  write("vector_ok", encode(vector_of({1.5, -2, 3})));
  write("vector_other_size", encode(vector_of({1, 2})));
  write("vector_nan", encode(vector_of({1, nan, 3})));
  write("vector_out_of_bounds", encode(vector_of({1, 1e6, 3})));
  std::vector<std::uint8_t> truncated = encode(vector_of({1, 2, 3}));
  truncated.resize(truncated.size() - 5);
  write("vector_truncated", truncated);
  std::vector<std::uint8_t> corrupt = encode(vector_of({1, 2, 3}));
  const std::size_t n_at = 8 + 8 + 8 + 4 + 5;  // fingerprint, utime, tick, string length, "seed\0"
  corrupt[n_at] = 0x7f;  // n = 2^31 - ...: more doubles than bytes
  write("vector_corrupt_length", corrupt);

  sotvsa::matrix_t m{};
  m.tick = 3;
  m.name = "m";
  m.rows = 2;
  m.cols = 3;
  m.n = 6;
  m.data = {1, 2, 3, 4, 5, 6};
  write("matrix_ok", encode(m));
  m.rows = 3;
  m.cols = 2;
  write("matrix_transposed", encode(m));

  sotvsa::joint_references_t r{};
  r.tick = 11;
  r.n = 4;
  r.tau_ref = {1, 2, 3, 4};
  r.stiffness_ref = {10, 20, 30, 40};
  write("joint_references_ok", encode(r));

  sotvsa::joint_state_t s{};
  s.tick = 12;
  s.n = 4;
  s.q = {0.1, 0.2, 0.3, 0.4};
  s.dq = {0, 0, 0, 0};
  s.tau = {1, 1, 1, 1};
  s.stiffness = {100, 100, 100, 100};
  write("joint_state_ok", encode(s));

  // A free-floating robot with 3 joints (the fuzzer's subscriber: nq 10, nv 9, 2 contact
  // points, one foot's wrench), and the same with a quaternion of norm 2.
  sotvsa::robot_state_t rs{};
  rs.tick = 13;
  rs.nq = 10;
  rs.nv = 9;
  rs.q = {0.1, 0.2, 0.6, 0, 0, 0.6, 0.8, 0.1, -0.2, 0.3};
  rs.v = {0, 0, 0, 0, 0, 0, 1, 2, 3};
  rs.nc = 2;
  rs.contact = {1, 0};
  rs.nw = 6;
  rs.foot_wrench = {1, 2, 50, 0.1, 0.2, 0.3};
  write("robot_state_ok", encode(rs));
  rs.q = {0.1, 0.2, 0.6, 0, 0, 1.2, 1.6, 0.1, -0.2, 0.3};
  write("robot_state_bad_quaternion", encode(rs));

  sotvsa::graph_status_t g{};
  g.tick = 5;
  g.graph = "pub";
  g.rate_hz = 10000;
  write("graph_status", encode(g));
  write("tiny", {0x01, 0x02, 0x03});
  return 0;
}
