// Seeded mutation test of the YAML readers (issue 10.9): every shipped
// campaign example, cell and trajectory file is mutated N times (a mapping
// replaced by a scalar, a scalar by a list, a key deleted, a number replaced
// by NaN / inf / 1e308 / text..., the file truncated) and read by its reader.
// The only acceptable outcomes are success and InputError (the CLI's exit 0
// and 2): any other exception (exit 1, "internal error") fails the test and
// prints the mutated text.
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "metrobot/core/error.hpp"
#include "metrobot/jobs/campaign_jobs.hpp"
#include "metrobot/jobs/campaign_plan.hpp"
#include "metrobot/jobs/run_job.hpp"
#include "metrobot/jobs/scan_jobs.hpp"
#include "metrobot/planning/environment.hpp"
#include "metrobot/planning/trajectories.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using namespace metrobot;

namespace {

const std::string kSrc = METROBOT_SOURCE_DIR;
constexpr unsigned kSeed = 20261217;  // echoed in failure messages
constexpr int kMutationsPerFile = 40;

/// Every node of a document, depth first, with its parent and key/index.
struct Slot {
  YAML::Node parent;  // map or sequence (undefined for the root)
  std::string key;    // map key, or "" for a sequence element
  size_t index = 0;
  YAML::Node node;
};

void collect(const YAML::Node& n, std::vector<Slot>& out) {
  if (n.IsMap()) {
    for (auto it = n.begin(); it != n.end(); ++it) {
      out.push_back({n, it->first.as<std::string>(), 0, it->second});
      collect(it->second, out);
    }
  } else if (n.IsSequence()) {
    for (size_t i = 0; i < n.size(); ++i) {
      out.push_back({n, "", i, n[i]});
      collect(n[i], out);
    }
  }
}

bool is_number(const YAML::Node& n) {
  if (!n.IsScalar()) return false;
  try {
    (void)n.as<double>();
    return true;
  } catch (const YAML::Exception&) {
    return false;
  }
}

void replace(Slot& s, const YAML::Node& with) {
  if (s.key.empty())
    s.parent[s.index] = with;
  else
    s.parent[s.key] = with;
}

/// One seeded mutation of `text`; `what` describes it.
std::string mutate(const std::string& text, std::mt19937& rng, std::string& what) {
  std::uniform_int_distribution<int> kind_d(0, 4);
  const int kind = kind_d(rng);
  if (kind == 4) {  // truncate
    std::uniform_int_distribution<size_t> at(0, text.size());
    const size_t n = at(rng);
    what = fmt::format("truncated at byte {}", n);
    return text.substr(0, n);
  }
  YAML::Node root = YAML::Load(text);
  std::vector<Slot> slots;
  collect(root, slots);
  if (slots.empty()) {
    what = "unchanged (no node)";
    return text;
  }
  static const std::vector<std::string> bad_numbers = {".nan", ".inf", "-.inf", "1e308",      "-1e308", "1e-308",
                                                       "text", "0",    "-1",    "2147483648", "1e9"};
  // pick a slot of the right kind when there is one
  for (int attempt = 0; attempt < 50; ++attempt) {
    std::uniform_int_distribution<size_t> pick(0, slots.size() - 1);
    Slot s = slots[pick(rng)];
    const std::string where = s.key.empty() ? fmt::format("[{}]", s.index) : s.key;
    if (kind == 0 && (s.node.IsMap() || s.node.IsSequence())) {
      replace(s, YAML::Node("x"));
      what = "a mapping/list replaced by a scalar at " + where;
    } else if (kind == 1 && s.node.IsScalar()) {
      YAML::Node list(YAML::NodeType::Sequence);
      list.push_back(1);
      list.push_back("a");
      replace(s, list);
      what = "a scalar replaced by a list at " + where;
    } else if (kind == 2 && !s.key.empty()) {
      s.parent.remove(s.key);
      what = "key deleted: " + where;
    } else if (kind == 3 && is_number(s.node)) {
      std::uniform_int_distribution<size_t> b(0, bad_numbers.size() - 1);
      const std::string v = bad_numbers[b(rng)];
      replace(s, YAML::Node(v));
      what = fmt::format("number {} replaced by {} at {}", s.node.Scalar(), v, where);
    } else {
      continue;
    }
    YAML::Emitter e;
    e << root;
    return e.c_str();
  }
  what = "unchanged (no node of that kind)";
  return text;
}

struct Reader {
  std::string file;  // relative to the source dir
  std::function<void(const std::string&)> read;
};

void run_mutations(const std::vector<Reader>& readers, int& runs, int& input_errors) {
  const std::string tmp = testutil::temp_dir("mutations");
  // Mutated files go to tmp/mut/<dir>/; the campaign examples' relative
  // cell paths (../data/cells/...) resolve to unmutated copies of the cells.
  fs::create_directories(tmp + "/mut/data/cells");
  for (const auto& c : fs::directory_iterator(kSrc + "/data/cells"))
    fs::copy_file(c.path(), tmp + "/mut/data/cells/" + c.path().filename().string());
  std::mt19937 rng(kSeed);
  for (const auto& r : readers) {
    const std::string original = testutil::slurp(kSrc + "/" + r.file);
    ASSERT_FALSE(original.empty()) << r.file;
    const fs::path rel = r.file;
    const std::string target = tmp + "/mut/" + rel.parent_path().filename().string() + "/" + rel.filename().string();
    fs::create_directories(fs::path(target).parent_path());
    for (int m = 0; m <= kMutationsPerFile; ++m) {  // m = 0: the shipped file itself, which must read
      std::string what = "unmutated";
      const std::string text = m == 0 ? original : mutate(original, rng, what);
      testutil::spit(target, text);
      ++runs;
      try {
        r.read(target);
      } catch (const InputError&) {
        ++input_errors;
        EXPECT_NE(m, 0) << r.file << ": the shipped file must read";
      } catch (const std::exception& e) {
        ADD_FAILURE() << r.file << " (seed " << kSeed << ", mutation " << m << ": " << what
                      << "): not an InputError: " << e.what() << "\n--- mutated text ---\n"
                      << text;
      }
    }
  }
  fs::remove_all(tmp);
}

}  // namespace

TEST(YamlMutations, EveryReaderGivesSuccessOrInputErrorNeverAnotherException) {
  auto campaign = [](const std::string& p) {
    (void)jobs::read_campaign_config(p);
    (void)jobs::campaign_input_files(p);
    (void)jobs::read_campaign_plan_inputs(p);
  };
  auto cell = [](const std::string& p) { (void)plan::Environment::from_yaml_file(p); };
  const plan::Environment table_wall = plan::Environment::from_yaml_file(kSrc + "/data/cells/table-wall.yaml");
  auto trajectory = [&](const std::string& p) {
    const auto spec = plan::TrajectorySpec::from_yaml_file(p);
    (void)plan::generate_trajectory(spec, table_wall);
  };
  // The main job's and the scan's configurations (read only: nothing runs).
  auto run_config = [](const std::string& p) { (void)jobs::RunConfig::from_yaml(p); };
  auto scan_config = [](const std::string& p) { jobs::ScanRunConfig::from_yaml(p).validate(); };
  std::vector<Reader> readers;
  struct Kind {
    std::string dir, prefix;
    std::function<void(const std::string&)> read;
  };
  for (const auto& kind : std::vector<Kind>{{"examples", "campaign-", campaign},
                                            {"examples", "run-", run_config},
                                            {"examples", "scan-", scan_config},
                                            {"data/cells", "", cell},
                                            {"data/trajectories", "", trajectory}}) {
    std::vector<std::string> names;
    for (const auto& f : fs::directory_iterator(kSrc + "/" + kind.dir)) {
      const std::string n = f.path().filename().string();
      if (f.path().extension() != ".yaml" || n.rfind(kind.prefix, 0) != 0) continue;
      names.push_back(n);
    }
    std::sort(names.begin(), names.end());
    for (const auto& n : names) readers.push_back({kind.dir + "/" + n, kind.read});
  }
  ASSERT_GE(readers.size(), 9u);  // 3 campaign, 1 run and 1+ scan examples, 2 cells, 2 trajectories
  int runs = 0, input_errors = 0;
  run_mutations(readers, runs, input_errors);
  std::printf("yaml mutations (seed %u): %d reads of %zu files, %d InputError, %d accepted\n", kSeed, runs,
              readers.size(), input_errors, runs - input_errors);
  EXPECT_GT(input_errors, runs / 4);  // the mutations do break the files
}
