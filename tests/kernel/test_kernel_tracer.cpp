// Tracer: the CSV it writes (header and exact values, read back), nothing dropped in a
// fast run with a small ring, decimation, and signals deleted while recorded.
#include "test_entities.hpp"

#include "sotvsa/kernel/tracer.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cerrno>
#include <cstring>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <unistd.h>

using namespace sotvsa;
using namespace sotvsa::test;
using testing::HasSubstr;

namespace {
// A file in /tmp unique to this process and test, removed at the end of the test.
struct TempCsv {
  std::string path;
  TempCsv() {
    const auto* info = testing::UnitTest::GetInstance()->current_test_info();
    path = "/tmp/sotvsa_kt_" + std::to_string(::getpid()) + "_" + info->name() + ".csv";
  }
  ~TempCsv() { std::remove(path.c_str()); }
};

struct Csv {
  std::string header;
  std::vector<std::vector<std::string>> rows;
};
Csv read_csv(const std::string& path) {
  Csv csv;
  std::ifstream in(path);
  std::getline(in, csv.header);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
    csv.rows.push_back(std::move(cells));
  }
  return csv;
}
double num(const std::string& s) { return std::strtod(s.c_str(), nullptr); }

// A tracer "tr" recording `signals`, in this order, into the file at `path`.
Tracer& tracer(Graph& g, std::initializer_list<SignalBase*> signals, const std::string& path) {
  auto& tr = g.add<Tracer>("tr");
  for (SignalBase* signal : signals) tr.record(*signal);
  tr.open(path);
  return tr;
}
}  // namespace

TEST(Tracer, WritesAHeaderAndTheExactValuesOfEachTick) {
  TempCsv file;
  Graph g(1e-3);
  auto& src = g.add<TickSource>("src");
  src.scale = 0.1;  // values with no short decimal form: the CSV must round-trip them
  g.add<VecClock>("v", 2);
  auto& tr = g.add<Tracer>("tr");
  tr.record(src.out);
  tr.call("record", {Value(std::string("v.out"))});
  tr.open(file.path);
  g.run(100);
  tr.close();
  EXPECT_EQ(tr.rows_written(), 100u);
  const Csv csv = read_csv(file.path);
  EXPECT_EQ(csv.header, "tick,time,src.out,v.out[0],v.out[1]");
  ASSERT_EQ(csv.rows.size(), 100u);
  for (Tick t = 0; t < 100; ++t) {
    const auto& r = csv.rows[static_cast<std::size_t>(t)];
    ASSERT_EQ(r.size(), 5u);
    EXPECT_EQ(r[0], std::to_string(t));
    EXPECT_EQ(num(r[1]), static_cast<double>(t) * 1e-3);
    EXPECT_EQ(num(r[2]), 0.1 * static_cast<double>(t));
    EXPECT_EQ(num(r[3]), static_cast<double>(t));
    EXPECT_EQ(num(r[4]), 2.0 * static_cast<double>(t));
  }
}

namespace {
// Outputs of the other value types: int t, bool (t odd), matrix [[t, 2t], [3t, 4t]].
class Typed final : public Entity {
public:
  Typed(Graph& g, std::string name) : Entity(g, std::move(name), "Typed", "one output per type") {
    for (OutputBase* o : {static_cast<OutputBase*>(&i), static_cast<OutputBase*>(&b), static_cast<OutputBase*>(&m)}) {
      o->depends_on({});
      o->set_time_dependent(true);
    }
  }
  Output<std::int64_t>& i = add_output<std::int64_t>("i", "t", [](std::int64_t& y, Tick t) { y = t; });
  Output<bool>& b = add_output<bool>("b", "t odd", [](bool& y, Tick t) { y = t % 2 == 1; });
  Output<Eigen::MatrixXd>& m = add_output<Eigen::MatrixXd>("m", "t [[1, 2], [3, 4]]", [](Eigen::MatrixXd& y, Tick t) {
    y.resize(2, 2);
    y << 1, 2, 3, 4;
    y *= static_cast<double>(t);
  });
};
}  // namespace

// A file that cannot take the rows (a full disk: /dev/full) is an error at the end of the
// run that says what was lost and why, not a silently empty file; the graph stays usable.
TEST(Tracer, AWriteFailureIsAnErrorThatSaysWhatWasLost) {
  if (std::FILE* f = std::fopen("/dev/full", "w")) std::fclose(f);
  else GTEST_SKIP() << "no /dev/full here";
  Graph g(1e-3);
  auto& src = g.add<TickSource>("src");
  auto& tr = tracer(g, {&src.out}, "/dev/full");
  const std::string msg = error_of([&] { g.run(20000); });  // more than stdio's buffer
  EXPECT_NE(msg.find("writing /dev/full failed after"), std::string::npos) << msg;
  EXPECT_NE(msg.find(std::strerror(ENOSPC)), std::string::npos) << msg;
  EXPECT_NE(msg.find("the rows after that are lost"), std::string::npos) << msg;
  // Reported once: the graph goes on (without the file).
  TempCsv file;
  tr.open(file.path);
  g.run(10);
  tr.close();
  EXPECT_EQ(tr.rows_written(), 10u);
}

TEST(Tracer, WritesIntBoolAndMatrixSignalsColumnMajor) {
  TempCsv file;
  Graph g;
  auto& e = g.add<Typed>("e");
  auto& tr = tracer(g, {&e.i, &e.b, &e.m}, file.path);
  g.run(3);
  tr.close();
  const Csv csv = read_csv(file.path);
  EXPECT_EQ(csv.header, "tick,time,e.i,e.b,e.m[0],e.m[1],e.m[2],e.m[3]");
  ASSERT_EQ(csv.rows.size(), 3u);
  EXPECT_THAT(csv.rows[2], testing::ElementsAre("2", testing::_, "2", "0", "2", "6", "4", "8"));
  EXPECT_THAT(csv.rows[1], testing::ElementsAre("1", testing::_, "1", "1", "1", "3", "2", "4"));
}

TEST(Tracer, ForcesTheEvaluationOfWhatItRecords) {
  TempCsv file;
  Graph g;
  auto& src = g.add<TickSource>("src");  // not a sink: only the tracer reads it
  tracer(g, {&src.out}, file.path);
  g.run(10);
  EXPECT_EQ(src.computes, 10);
}

TEST(Tracer, FastRunWithASmallRingDropsNothing) {
  TempCsv file;
  Graph g;
  auto& src = g.add<TickSource>("src");
  auto& tr = g.add<Tracer>("tr");
  tr.set_parameter("capacity", Value(std::int64_t{64}));  // the tick waits for the writer
  tr.record(src.out);
  tr.open(file.path);
  g.run(100000);
  tr.flush();
  EXPECT_EQ(tr.rows_written(), 100000u);
  EXPECT_EQ(tr.dropped(), 0u);
  tr.close();
  const Csv csv = read_csv(file.path);
  ASSERT_EQ(csv.rows.size(), 100000u);
  for (std::size_t i = 0; i < csv.rows.size(); ++i)
    if (csv.rows[i][0] != std::to_string(i) || num(csv.rows[i][2]) != static_cast<double>(i))
      FAIL() << "row " << i << " is tick " << csv.rows[i][0];
}

TEST(Tracer, DecimationRecordsOneTickInN) {
  TempCsv file;
  Graph g;
  auto& src = g.add<TickSource>("src");
  auto& tr = g.add<Tracer>("tr");
  tr.set_parameter("decimation", Value(std::int64_t{10}));
  tr.record(src.out);
  tr.open(file.path);
  g.run(1000);
  tr.close();
  const Csv csv = read_csv(file.path);
  ASSERT_EQ(csv.rows.size(), 100u);
  for (std::size_t i = 0; i < csv.rows.size(); ++i) EXPECT_EQ(csv.rows[i][0], std::to_string(10 * i));
}

TEST(Tracer, BadDecimationIsRefused) {
  Graph g;
  auto& tr = g.add<Tracer>("tr");
  EXPECT_THAT(error_of([&] { tr.set_parameter("decimation", Value(std::int64_t{0})); }),
              HasSubstr("decimation must be >= 1"));
}

// Two clocks, a and b, recorded by tracer tr (b to be deleted while recording).
struct TwoRecordedClocks {
  Graph g;
  TickSource& a = g.add<TickSource>("a");
  TickSource& b = g.add<TickSource>("b");
  Tracer& tr = g.add<Tracer>("tr");
  TwoRecordedClocks() {
    tr.record(a.out);
    tr.record(b.out);
  }
};

TEST(Tracer, DeletingARecordedEntityWhileRecordingLeavesNaNColumns) {
  TempCsv file;
  TwoRecordedClocks c;
  c.tr.open(file.path);
  c.g.run(5);
  c.g.remove("b");  // the tracer must drop its pointer, not read freed memory
  c.g.run(5);
  c.tr.close();
  const Csv csv = read_csv(file.path);
  EXPECT_EQ(csv.header, "tick,time,a.out,b.out");  // the layout stays
  ASSERT_EQ(csv.rows.size(), 10u);
  EXPECT_EQ(num(csv.rows[4][3]), 4.0);
  for (std::size_t i = 5; i < 10; ++i) {
    EXPECT_EQ(num(csv.rows[i][2]), static_cast<double>(i));
    EXPECT_TRUE(std::isnan(num(csv.rows[i][3]))) << csv.rows[i][3];
  }
}

TEST(Tracer, ReopeningAfterARecordedEntityWasDeletedDropsItsColumns) {
  TempCsv first, second;
  second.path += "2";
  TwoRecordedClocks c;
  c.tr.open(first.path);
  c.g.run(2);
  c.g.remove("b");
  c.tr.open(second.path);  // a new file: its header is written at the next tick
  c.g.run(2);
  c.tr.close();
  const Csv csv = read_csv(second.path);
  EXPECT_EQ(csv.header, "tick,time,a.out");
  ASSERT_EQ(csv.rows.size(), 2u);
  EXPECT_EQ(csv.rows[0][0], "2");
  std::remove(second.path.c_str());
}

TEST(Tracer, RecordingAfterTheFirstSampleIsRefused) {
  TempCsv file;
  Graph g;
  auto& a = g.add<TickSource>("a");
  auto& b = g.add<TickSource>("b");
  auto& tr = tracer(g, {&a.out}, file.path);
  g.run(1);
  EXPECT_THAT(error_of([&] { tr.record(b.out); }),
              HasSubstr("cannot add b.out to tracer tr after recording started"));
}

TEST(Tracer, OpeningAFileInAMissingFolderSaysWhy) {
  Graph g;
  auto& tr = g.add<Tracer>("tr");
  EXPECT_THAT(error_of([&] { tr.open("/nonexistent_dir_kt/x.csv"); }),
              HasSubstr("cannot open '/nonexistent_dir_kt/x.csv' for writing"));
}

TEST(Tracer, RecordedUnpluggedInputIsAnErrorBeforeTheRun) {
  TempCsv file;
  Graph g;
  auto& s = g.add<Scale>("s");
  tracer(g, {&s.u}, file.path);
  EXPECT_THROW(g.run(1), Error);
  EXPECT_EQ(g.now(), 0);
}
