// libFuzzer target: an experiment file (TOML text) through aippms::load_experiment, then what
// `aippms experiment` does with a loaded file before any plugin runs: the grid cells, their text, and the
// paper-shaped table (with no trials yet).
//
// load_experiment takes a path, so each input is written to an in-memory file (memfd) and loaded by its
// /proc/self/fd path; nothing touches the disk. A UsageError (or any aippms::Error) is the expected
// outcome of a bad file; a crash, a sanitizer report, another exception type, a hang or running out of
// memory is a finding. See README.md here.
#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>
#include <sys/mman.h>
#include <unistd.h>

#include "aippms/host/experiment.hpp"
#include "fuzz_support.hpp"

namespace {

int file = -1;
std::filesystem::path path;

void write_input(const std::uint8_t* data, std::size_t size) {
  if (ftruncate(file, 0) != 0) aippms::fuzz::finding(std::string("harness: ftruncate: ") + std::strerror(errno));
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = pwrite(file, data + done, size - done, static_cast<off_t>(done));
    if (n <= 0) aippms::fuzz::finding(std::string("harness: pwrite: ") + std::strerror(errno));
    done += static_cast<std::size_t>(n);
  }
}

// The loader's promises about a file it accepted.
void check(const aippms::Experiment& x) {
  using aippms::fuzz::finding;
  if (x.trials < 1) finding("accepted trials < 1");
  if (x.configurations.empty()) finding("accepted a file without configurations");
  std::size_t expected = 1;
  for (const auto& axis : x.grid) {
    if (axis.values.empty()) finding("accepted a grid axis without values: " + axis.key);
    expected *= axis.values.size();
  }
  // The loader allows up to 10^7 jobs; the cells and the table of a grid that large are the loader's
  // business, not this harness's (it would spend its time and memory there): check small grids only.
  if (expected > 100000) return;
  const auto cells = x.cells();
  if (cells.size() != expected) finding("cells() does not have one cell per combination of grid values");
  for (const auto& c : x.configurations)
    if (!c.paper.empty() && c.paper.size() != cells.size())
      finding("accepted a 'paper' list whose length is not the number of cells: " + c.name);
  for (const auto& cell : cells) (void)x.cell_text(cell);
  (void)aippms::experiment_table(x, std::vector<std::string>{});
}

#ifdef AIPPMS_FUZZ_SKIP_TOML_WHITESPACE_BUG
// With toml++ compiled in (AIPPMS_FUZZ_TOML_HEADER_ONLY, see CMakeLists.txt): whether the input holds a
// code point for which toml++ 3.3.0's is_non_ascii_horizontal_whitespace reaches its "unreachable"
// default case (a known bug): those of its table's blocks 0, 11 and 63 it does not list.
bool hits_known_toml_whitespace_bug(const std::uint8_t* data, std::size_t size) {
  for (std::size_t i = 0; i < size; ++i) {
    char32_t c = 0;
    std::size_t more = 0;
    if ((data[i] & 0xE0) == 0xC0) c = data[i] & 0x1F, more = 1;
    else if ((data[i] & 0xF0) == 0xE0) c = data[i] & 0x0F, more = 2;
    else continue;
    if (i + more >= size) break;
    bool ok = true;
    for (std::size_t k = 1; k <= more; ++k) {
      ok &= (data[i + k] & 0xC0) == 0x80;
      c = (c << 6) | (data[i + k] & 0x3F);
    }
    if (!ok || c < U'\xA1' || c > U'\uFEFE' || c == U'\u3000') continue;
    const auto block = (static_cast<std::uint64_t>(c) - 0xA0u) / 0x3FAu;
    if (block == 0 || block == 11 || block == 63) return true;
  }
  return false;
}
#endif

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  file = memfd_create("experiment.toml", MFD_CLOEXEC);
  if (file < 0) {
    // No memfd (an old kernel, a sandbox): a scratch file instead.
    std::string name = (std::filesystem::temp_directory_path() / "aippms-fuzz-experiment-XXXXXX.toml").string();
    file = mkstemps(name.data(), 5);
    if (file < 0) aippms::fuzz::finding(std::string("harness: no scratch file: ") + std::strerror(errno));
    path = name;
    std::atexit([] { std::filesystem::remove(path); });
  } else {
    path = "/proc/self/fd/" + std::to_string(file);
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
#ifdef AIPPMS_FUZZ_SKIP_TOML_WHITESPACE_BUG
  if (hits_known_toml_whitespace_bug(data, size)) return -1;  // -1: not added to the corpus
#endif
  write_input(data, size);
  aippms::fuzz::expect_only_aippms_errors("load_experiment", [] { check(aippms::load_experiment(path)); });
  return 0;
}
