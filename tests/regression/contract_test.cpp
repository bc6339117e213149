// Property harness (#12): structurally valid but extreme scenarios, derived from the examples by
// a seeded mutation of their numbers, through `slung plan` and `slung simulate` under a
// --time-limit. The contract: exit 0, 1 or 2 only (no signal), the budget honoured, a result
// that reads back (finite numbers, shapes) whenever one is written, exit 0 only with
// `solved`/`reached`, exit 2 naming the file and a key it was given, no temporary left behind.
// docs/fuzzing.md has the longer run (SLUNG_CONTRACT_CASES).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "slung/core/error.hpp"
#include "slung/core/random.hpp"
#include "slung/io/result_io.hpp"
#include "cli_run.hpp"

namespace fs = std::filesystem;

namespace {

using slung::test::CliRun;
CliRun run(const std::string& args) { return slung::test::run_cli(args); }

struct Leaf {
  std::string key;  // dotted path as the reader names it: obstacles[1].center
  YAML::Node node;
};

void numeric_leaves(YAML::Node n, const std::string& path, std::vector<Leaf>& out) {
  if (n.IsMap()) {
    for (auto it = n.begin(); it != n.end(); ++it) {
      const std::string k = it->first.as<std::string>();
      numeric_leaves(it->second, path.empty() ? k : path + "." + k, out);
    }
  } else if (n.IsSequence()) {
    for (std::size_t i = 0; i < n.size(); ++i) numeric_leaves(n[i], fmt::format("{}[{}]", path, i), out);
  } else if (n.IsScalar()) {
    const std::string s = n.Scalar();
    char* end = nullptr;
    std::strtod(s.c_str(), &end);
    if (!s.empty() && end && *end == '\0') out.push_back({path, n});
  }
}

// Values at and beyond the edges of every documented range.
constexpr const char* kExtremes[] = {"0",     "-1",        "-0.0",  "1e-300", "4.9e-324", "1e-12", "1e-6",
                                     "0.5",   "2",         "1e3",   "1e6",    "1e9",      "1e12",  "1e300",
                                     "-1e9",  ".nan",      ".inf",  "-.inf",  "2147483648", "9223372036854775808",
                                     "-2147483649", "3.5"};

constexpr const char* kExamples[] = {"gap.yaml",         "zigzag.yaml",   "free.yaml",
                                     "team_cluttered.yaml", "team_four.yaml", "team_narrow.yaml"};

struct Case {
  std::string yaml;
  std::vector<std::string> keys;
};

Case mutate(std::uint64_t seed) {
  slung::Random rng(seed, 0xC0A7);
  const std::string ex = kExamples[rng.integer(0, std::size(kExamples) - 1)];
  YAML::Node root = YAML::LoadFile(std::string(SLUNG_SOURCE_DIR) + "/examples/" + ex);
  // Single examples fly either planning model (#13), and the delay is a number to mutate.
  if (ex.rfind("team_", 0) != 0 && rng.integer(0, 1) == 1) {
    root["vehicle"]["attitude_model"] = "time_delay";
    root["vehicle"]["attitude_response"]["delay"] = 0.119;
  }
  std::vector<Leaf> leaves;
  numeric_leaves(root, "", leaves);
  Case c;
  const int count = static_cast<int>(rng.integer(1, 3));
  for (int m = 0; m < count && !leaves.empty(); ++m) {
    Leaf& leaf = leaves[static_cast<std::size_t>(rng.integer(0, static_cast<std::int64_t>(leaves.size()) - 1))];
    const char* v = kExtremes[rng.integer(0, std::size(kExtremes) - 1)];
    leaf.node = YAML::Node(std::string(v));
    c.keys.push_back(leaf.key);
  }
  YAML::Emitter e;
  e << root;
  c.yaml = std::string("# from examples/") + ex + "\n" + e.c_str() + "\n";
  return c;
}

bool names_a_key(const std::string& msg, const std::vector<std::string>& keys) {
  for (const auto& k : keys) {
    if (msg.find(k) != std::string::npos) return true;
    // a list element may be named by the list ("obstacles[2]" for "obstacles[2].center[0]")
    const std::size_t dot = k.rfind('.');
    if (dot != std::string::npos && msg.find(k.substr(0, dot)) != std::string::npos) return true;
    const std::size_t br = k.rfind('[');
    if (br != std::string::npos && br > 0 && msg.find(k.substr(0, br)) != std::string::npos) return true;
  }
  return false;
}

int env_int(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v ? std::atoi(v) : fallback;
}

// Exit codes seen per command (printed by each shard: how much of the contract was exercised).
struct Tally {
  int exit[3] = {0, 0, 0};
};

void check_case(const std::string& command, std::uint64_t seed, double limit, Tally& tally) {
  const Case c = mutate(seed);
  const fs::path dir = fs::temp_directory_path() / fmt::format("slung-contract-{}-{}-{}", ::getpid(), command, seed);
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path sc = dir / fmt::format("case_{}.yaml", seed);
  std::ofstream(sc) << c.yaml;
  const fs::path out = dir / "out.json";
  const CliRun r = run(fmt::format("{} {} -o {} --time-limit {}", command, sc.string(), out.string(), limit));
  std::string keys;
  for (const auto& k : c.keys) keys += " " + k;
  const std::string ctx = fmt::format("{} seed {} (mutated:{})\n{}\n{}", command, seed, keys, r.output, c.yaml);
  ASSERT_TRUE(r.code == 0 || r.code == 1 || r.code == 2) << "exit " << r.code << ": " << ctx;
  ++tally.exit[r.code];
  // the budget plus start-up, reading and writing, on a loaded 2-core machine
  EXPECT_LT(r.seconds, limit + 5.0) << ctx;
  if (r.code == 2) {
    EXPECT_NE(r.output.find(sc.filename().string()), std::string::npos) << "no file name: " << ctx;
    EXPECT_TRUE(names_a_key(r.output, c.keys)) << "no mutated key named: " << ctx;
    EXPECT_FALSE(fs::exists(out)) << ctx;
  } else {
    ASSERT_TRUE(fs::exists(out)) << ctx;
    nlohmann::json j;
    try {
      j = slung::io::load_result(out.string());
    } catch (const slung::InvalidInput& e) {
      ADD_FAILURE() << "the result does not read back: " << e.what() << "\n" << ctx;
      return;
    }
    if (r.code == 0) {
      EXPECT_EQ(j["status"], command == "plan" ? "solved" : "reached") << ctx;
    }
  }
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(name == sc.filename().string() || name == "out.json") << "left behind: " << name << "\n" << ctx;
  }
  fs::remove_all(dir);
}

// Shards so that ctest -j runs them side by side.
class Contract : public ::testing::TestWithParam<int> {};
constexpr int kShards = 4;

TEST_P(Contract, PlanHonoursTheContractOnExtremeScenarios) {
  const int cases = env_int("SLUNG_CONTRACT_CASES", 40);
  Tally t;
  for (int k = GetParam(); k < cases; k += kShards) check_case("plan", 1000 + static_cast<std::uint64_t>(k), 2.0, t);
  std::printf("plan: exit 0: %d, exit 1: %d, exit 2: %d\n", t.exit[0], t.exit[1], t.exit[2]);
}

TEST_P(Contract, SimulateHonoursTheContractOnExtremeScenarios) {
  const int cases = env_int("SLUNG_CONTRACT_CASES", 40) / 4;
  Tally t;
  for (int k = GetParam(); k < cases; k += kShards)
    check_case("simulate", 5000 + static_cast<std::uint64_t>(k), 3.0, t);
  std::printf("simulate: exit 0: %d, exit 1: %d, exit 2: %d\n", t.exit[0], t.exit[1], t.exit[2]);
}

INSTANTIATE_TEST_SUITE_P(Shards, Contract, ::testing::Range(0, kShards));

// The committed seed corpus of the fuzzers holds one case of every class of hostile input found
// so far (#12: crashes, hangs, nulls, exit-code breaks); its first line says what `slung plan`
// must answer ("# expect: exit 2 key vehicles.count"; the examples: exit 0). A regression test
// per class.
TEST(ContractCorpus, EveryClassKeepsItsAnswer) {
  const fs::path corpus = fs::path(SLUNG_SOURCE_DIR) / "fuzz" / "corpus" / "scenario";
  const fs::path dir = fs::temp_directory_path() / fmt::format("slung-contract-corpus-{}", ::getpid());
  fs::create_directories(dir);
  int cases = 0;
  for (const auto& entry : fs::directory_iterator(corpus)) {
    if (entry.path().extension() != ".yaml") continue;
    std::ifstream in(entry.path());
    std::string first;
    std::getline(in, first);
    int expect = 0;
    std::string key;
    if (first.rfind("# expect: exit ", 0) == 0) {
      expect = std::atoi(first.c_str() + 15);
      const std::size_t k = first.find(" key ");
      if (k != std::string::npos) key = first.substr(k + 5);
    }
    const fs::path out = dir / "out.json";
    fs::remove(out);
    const CliRun r = run(fmt::format("plan {} -o {} --time-limit 10", entry.path().string(), out.string()));
    const std::string ctx = entry.path().filename().string() + ": " + r.output;
    ++cases;
    EXPECT_EQ(r.code, expect) << ctx;
    EXPECT_LT(r.seconds, 15.0) << ctx;
    if (r.code == 2) {
      EXPECT_NE(r.output.find(entry.path().filename().string()), std::string::npos) << ctx;
      if (!key.empty() && key != "(document)") {
        EXPECT_NE(r.output.find(key + ":"), std::string::npos) << ctx;
      }
      EXPECT_FALSE(fs::exists(out)) << ctx;
    } else if (r.code == 0 || r.code == 1) {
      EXPECT_NO_THROW(slung::io::load_result(out.string())) << ctx;
    }
  }
  EXPECT_GE(cases, 20);
  fs::remove_all(dir);
}

}  // namespace
