// SPDX-License-Identifier: MIT
// cuberelief_fuzz_replay TARGET [PATH | --seeds PATH | --recorded FILE PATH]...: runs every file
// under the paths (files or folders, read recursively) through the fuzz target, as libFuzzer
// would, in any build, and checks how each ends. ctest replays the seed and regression corpora of
// every target with it (tests/fuzz/CMakeLists.txt), so a reader that starts refusing its valid
// seeds, or an input that once crashed a reader and now crashes it again or ends otherwise than
// recorded, fails the suite.
//   PATH                   each file may load or be refused as bad input (anything else aborts)
//   --seeds PATH           each file must load: the seeds are valid files of the format
//   --recorded FILE PATH   each file must end as FILE records it ("TARGET/NAME loaded|refused",
//                          NAME relative to PATH), and FILE's every entry for TARGET must be
//                          found; PATH may be missing (no inputs, so no entries for TARGET)
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "fuzz_targets.h"

namespace fs = std::filesystem;

namespace {

enum class Expect { Either, Load, Refuse };

const char* expectName(Expect e) {
  return e == Expect::Load ? "loaded" : e == Expect::Refuse ? "refused" : "either";
}

struct Input {
  fs::path file;
  std::string key;  // TARGET/NAME, NAME relative to the folder given
  Expect expect = Expect::Either;
  bool recorded = false;  // judged by a --recorded file
};

// The outcomes FILE records for `target`, by TARGET/NAME. Lines: "TARGET/NAME loaded|refused";
// '#' starts a comment. Returns false (printing why) on a malformed line.
bool readOutcomes(const std::string& path, const std::string& target,
                  std::map<std::string, Expect>& out) {
  std::ifstream in(path);
  if (!in) {
    std::fprintf(stderr, "%s: cannot read\n", path.c_str());
    return false;
  }
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    line = line.substr(0, line.find('#'));
    std::istringstream words(line);
    std::string key, outcome, extra;
    if (!(words >> key)) continue;
    const bool ok = bool(words >> outcome) && !(words >> extra) &&
                    (outcome == "loaded" || outcome == "refused") &&
                    key.find('/') != std::string::npos && key.find('/') > 0;
    if (!ok) {
      std::fprintf(stderr, "%s:%d: expected \"TARGET/NAME loaded|refused\"\n", path.c_str(), n);
      return false;
    }
    if (key.compare(0, target.size() + 1, target + "/") == 0)
      out[key] = outcome == "loaded" ? Expect::Load : Expect::Refuse;
  }
  return true;
}

// The files under `path`, as inputs keyed by TARGET/NAME; false where there is no such path
// (unless `may_be_missing`: a target without regression inputs has no folder of them).
bool collect(const std::string& target, const fs::path& path, Expect expect,
             std::vector<Input>& out, bool may_be_missing = false) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    std::vector<fs::path> files;
    for (const auto& e : fs::recursive_directory_iterator(path))
      if (e.is_regular_file()) files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const fs::path& f : files)
      out.push_back({f, target + "/" + f.lexically_relative(path).generic_string(), expect});
    return true;
  }
  if (fs::is_regular_file(path, ec)) {
    out.push_back({path, target + "/" + path.filename().generic_string(), expect});
    return true;
  }
  if (may_be_missing && !fs::exists(path, ec)) return true;
  std::fprintf(stderr, "%s: no such file or folder\n", path.string().c_str());
  return false;
}

int usage(const char* argv0) {
  std::fprintf(stderr,
               "usage: %s TARGET [PATH | --seeds PATH | --recorded FILE PATH]...\ntargets:", argv0);
  for (const auto& t : cr::fuzz::fuzzTargets()) std::fprintf(stderr, " %s", t.name);
  std::fprintf(stderr, "\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) return usage(argv[0]);
  const cr::fuzz::FuzzTarget* target = cr::fuzz::findFuzzTarget(argv[1]);
  if (!target) {
    std::fprintf(stderr, "no fuzz target '%s'\n", argv[1]);
    return usage(argv[0]);
  }
  const std::string name = target->name;
  std::vector<Input> inputs;
  std::map<std::string, Expect> recorded;
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--seeds") {
      if (i + 1 >= argc) return usage(argv[0]);
      if (!collect(name, argv[++i], Expect::Load, inputs)) return 2;
    } else if (arg == "--recorded") {
      if (i + 2 >= argc) return usage(argv[0]);
      if (!readOutcomes(argv[++i], name, recorded)) return 2;
      const size_t first = inputs.size();
      if (!collect(name, argv[++i], Expect::Either, inputs, true)) return 2;
      for (size_t k = first; k < inputs.size(); ++k) inputs[k].recorded = true;
    } else if (!collect(name, arg, Expect::Either, inputs)) {
      return 2;
    }
  }
  size_t loaded = 0, wrong = 0;
  std::set<std::string> seen;
  for (Input& in : inputs) {
    std::fprintf(stderr, "%s\n", in.file.string().c_str());
    if (in.recorded) {
      seen.insert(in.key);
      const auto it = recorded.find(in.key);
      if (it == recorded.end()) {
        std::fprintf(stderr,
                     "%s: no recorded outcome: once it no longer crashes, add \"%s "
                     "loaded\" or \"%s refused\" to the outcomes file\n",
                     in.file.string().c_str(), in.key.c_str(), in.key.c_str());
        ++wrong;
      } else {
        in.expect = it->second;
      }
    }
    std::ifstream file(in.file, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(file)),
                            std::istreambuf_iterator<char>());
    const bool ok = cr::fuzz::runFuzzInput(*target, reinterpret_cast<const uint8_t*>(bytes.data()),
                                           bytes.size());
    loaded += ok;
    if (in.expect != Expect::Either && ok != (in.expect == Expect::Load)) {
      std::fprintf(stderr, "%s: %s where it must be %s\n", in.file.string().c_str(),
                   ok ? "loaded" : "refused as bad input", expectName(in.expect));
      ++wrong;
    }
  }
  for (const auto& [key, expect] : recorded)
    if (!seen.count(key)) {
      std::fprintf(stderr, "%s is recorded (%s) but was not among the inputs\n", key.c_str(),
                   expectName(expect));
      ++wrong;
    }
  std::printf(
      "%s: %zu inputs replayed, none crashed: %zu loaded, %zu refused as bad input; %zu "
      "not as expected\n",
      name.c_str(), inputs.size(), loaded, inputs.size() - loaded, wrong);
  return inputs.empty() || wrong ? 1 : 0;
}
