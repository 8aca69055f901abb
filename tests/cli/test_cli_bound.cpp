// pztsim bound's cache across processes (scenarios/bound.hpp): a second process
// answers from DIR/bounds bit for bit, a damaged file or a file holding another
// problem's key is recomputed, and --no-cache or PZTSIM_CACHE_DIR=off keep the disk
// out of it.

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "tests/cli/cli_test_util.hpp"

namespace test_cli_bound {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim::cli_test;

namespace {

/// The raw texts of every `"KEY":VALUE` in a JSON text, in order.
std::vector<std::string> values_of(const std::string& json, const std::string& key) {
  std::vector<std::string> v;
  const std::string k = "\"" + key + "\":";
  for (std::size_t at = json.find(k); at != std::string::npos; at = json.find(k, at + 1)) {
    const std::size_t from = at + k.size();
    v.push_back(json.substr(from, json.find_first_of(",}", from) - from));
  }
  return v;
}

std::vector<fs::path> cache_files(const fs::path& dir) {
  std::vector<fs::path> v;
  std::error_code ec;
  if (!fs::is_directory(dir / "bounds", ec)) return v;
  for (const auto& e : fs::directory_iterator(dir / "bounds")) v.push_back(e.path());
  std::sort(v.begin(), v.end());
  return v;
}

/// `pztsim bound` of three double-integrator steps with the cache in `cache`.
Output bound(const std::string& cache, const TempDir& dir, const std::string& more = "") {
  return shell("PZTSIM_CACHE_DIR='" + cache + "' " + std::string(PZTSIM_BINARY) + " bound " +
                   example("double_integrator.yaml") +
                   " --json --tolerance '4 us' \"--set=cases=[50 nm, 1 um, 5 um]\" " + more,
               dir / "stderr.txt");
}

TEST(CliBound, ASecondProcessAnswersFromTheCacheBitForBit) {
  TempDir dir("bound_cache");
  const std::string cache = (dir / "cache").string();
  const Output first = bound(cache, dir);
  ASSERT_EQ(first.code, 0) << first.err;
  EXPECT_EQ(values_of(first.out, "cached"), std::vector<std::string>(3, "false"));
  ASSERT_EQ(cache_files(cache).size(), 3u) << "one file per case";

  const Output second = bound(cache, dir);
  ASSERT_EQ(second.code, 0) << second.err;
  EXPECT_EQ(values_of(second.out, "cached"), std::vector<std::string>(3, "true"));
  // The JSON numbers are the shortest round-trip texts: equal texts, equal doubles.
  for (const char* k : {"t_star", "grid", "change", "tolerance", "lp_solves", "converged"})
    EXPECT_EQ(values_of(second.out, k), values_of(first.out, k)) << k;
  ASSERT_EQ(values_of(first.out, "t_star").size(), 3u);

  // Damaged: the first file cut in half, the second holding the third's key (the
  // hash names the file, the key inside decides). Both are recomputed, the third
  // still answers, and the damaged files are replaced.
  const std::vector<fs::path> files = cache_files(cache);
  const std::string whole = slurp(files[0]);
  write_file(files[0], whole.substr(0, whole.size() / 2));
  fs::copy_file(files[2], files[1], fs::copy_options::overwrite_existing);
  const Output third = bound(cache, dir);
  ASSERT_EQ(third.code, 0) << third.err;
  const std::vector<std::string> cached = values_of(third.out, "cached");
  EXPECT_EQ(std::count(cached.begin(), cached.end(), "false"), 2) << third.out;
  EXPECT_EQ(values_of(third.out, "t_star"), values_of(first.out, "t_star"));
  EXPECT_EQ(slurp(files[0]).size(), whole.size()) << "the damaged file is rewritten";
  EXPECT_EQ(cache_files(cache).size(), 3u) << "no temporary file is left";
}

TEST(CliBound, NoCacheAndOffKeepTheDiskOutOfIt) {
  TempDir dir("bound_no_cache");
  const std::string cache = (dir / "cache").string();
  const Output first = bound(cache, dir, "--no-cache");
  ASSERT_EQ(first.code, 0) << first.err;
  EXPECT_EQ(values_of(first.out, "cached"), std::vector<std::string>(3, "false"));
  EXPECT_FALSE(fs::exists(cache));
  const Output off = bound("off", dir);
  ASSERT_EQ(off.code, 0) << off.err;
  EXPECT_EQ(values_of(off.out, "cached"), std::vector<std::string>(3, "false"));
  EXPECT_EQ(values_of(off.out, "t_star"), values_of(first.out, "t_star"));
}

}  // namespace

}  // namespace test_cli_bound
