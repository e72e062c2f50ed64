#include "aippms/host/registry.hpp"

#include <elf.h>

#include <cstring>
#include <fstream>
#include <optional>
#include <vector>

#include <algorithm>
#include <cstdlib>
#include <fmt/format.h>
#include <mutex>

#include <boost/dll/runtime_symbol_info.hpp>
#include <boost/dll/shared_library.hpp>

#include "aippms/core/error.hpp"

namespace aippms {

namespace {

// Libraries are kept until the process exits: unloading a plugin while any object, vtable or exception
// from it is alive crashes, and the gain is nil for a command-line tool.
void keep_loaded(boost::dll::shared_library library) {
  static std::mutex mutex;
  static auto* libraries = new std::vector<boost::dll::shared_library>();  // never destroyed, on purpose
  std::lock_guard lock(mutex);
  libraries->push_back(std::move(library));
}

bool is_shared_object_name(const std::filesystem::path& file) {
  const std::string name = file.filename().string();
  return name.size() > 3 && (name.ends_with(".so") || name.find(".so.") != std::string::npos);
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

}  // namespace

std::vector<std::string> closest_names(const std::string& name, const std::vector<std::string>& candidates,
                                       std::size_t how_many) {
  std::vector<std::pair<std::size_t, std::string>> scored;
  for (const auto& c : candidates) scored.emplace_back(edit_distance(name, c), c);
  std::stable_sort(scored.begin(), scored.end(), [](auto& x, auto& y) { return x.first < y.first; });
  std::vector<std::string> out;
  for (std::size_t i = 0; i < scored.size() && i < how_many; ++i) out.push_back(scored[i].second);
  return out;
}

std::vector<std::filesystem::path> Registry::default_search_path(const std::vector<std::filesystem::path>& extra) {
  std::vector<std::filesystem::path> folders;
  // The folder next to the core library: <libdir>/aippms/plugins when installed, <build>/plugins in a build.
  const std::filesystem::path core_dir = boost::dll::this_line_location().parent_path().string();
  for (const auto& candidate : {core_dir / "aippms" / "plugins", core_dir.parent_path() / "plugins"}) {
    std::error_code ec;
    if (std::filesystem::is_directory(candidate, ec)) {
      folders.push_back(candidate);
      break;
    }
  }
  if (const char* env = std::getenv("AIPPMS_PLUGIN_PATH")) {
    std::string path = env;
    std::size_t begin = 0;
    while (begin <= path.size()) {
      const std::size_t end = std::min(path.find(':', begin), path.size());
      if (end > begin) folders.emplace_back(path.substr(begin, end - begin));
      begin = end + 1;
    }
  }
  folders.insert(folders.end(), extra.begin(), extra.end());
  return folders;
}

void Registry::scan(const std::vector<std::filesystem::path>& folders) {
  for (const auto& folder : folders) {
    std::error_code ec;
    if (!std::filesystem::is_directory(folder, ec)) {
      diagnostics_.push_back({folder, "not a folder; no plugins loaded from it"});
      continue;
    }
    std::vector<std::filesystem::path> files;
    for (const auto& entry : std::filesystem::directory_iterator(folder, ec))
      if (entry.is_regular_file(ec)) files.push_back(entry.path());
    std::sort(files.begin(), files.end());  // a fixed order, so "first one wins" means the same everywhere
    for (const auto& file : files) load_file(file);
  }
}

namespace {

// What is wrong with an ELF shared object that dlopen would map past the file's end (a truncated copy:
// the loader maps its segments, and touching a page beyond the end raises SIGBUS), or nullopt. Only the
// headers are read; anything that is not a 64-bit ELF is left to dlopen's own error.
std::optional<std::string> truncated_elf(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  Elf64_Ehdr header{};
  if (!in.read(reinterpret_cast<char*>(&header), sizeof header)) return std::nullopt;
  if (std::memcmp(header.e_ident, ELFMAG, SELFMAG) != 0 || header.e_ident[EI_CLASS] != ELFCLASS64) return std::nullopt;
  std::error_code ec;
  const std::uint64_t size = std::filesystem::file_size(file, ec);
  if (ec) return std::nullopt;
  auto past_end = [size](std::uint64_t offset, std::uint64_t length) { return offset > size || length > size - offset; };
  if (past_end(header.e_phoff, std::uint64_t{header.e_phnum} * header.e_phentsize) ||
      past_end(header.e_shoff, std::uint64_t{header.e_shnum} * header.e_shentsize))
    return fmt::format("truncated: its headers lie past the end of the file ({} bytes)", size);
  if (header.e_phentsize != sizeof(Elf64_Phdr)) return std::nullopt;
  in.seekg(static_cast<std::streamoff>(header.e_phoff));
  for (int i = 0; i < header.e_phnum; ++i) {
    Elf64_Phdr segment{};
    if (!in.read(reinterpret_cast<char*>(&segment), sizeof segment)) return "truncated: its program headers are cut short";
    if (segment.p_type == PT_LOAD && past_end(segment.p_offset, segment.p_filesz))
      return fmt::format("truncated: a segment ends at byte {}, past the end of the file ({} bytes)",
                         segment.p_offset + segment.p_filesz, size);
  }
  return std::nullopt;
}

// What keeps an ELF shared object from being an aippms plugin, read from its dynamic symbol table
// without loading it, or nullopt. dlopen runs a library's constructors before we could ask it for
// anything, and some libraries end the process there: a sanitizer runtime aborts when it is not the
// first library loaded. So a file is loaded only if it defines both plugin symbols (plugin.hpp's
// AIPPMS_PLUGIN). Anything that is not a 64-bit little-endian ELF is left to dlopen's own error, which
// refuses it without running its code; the headers were bounds-checked by truncated_elf.
std::optional<std::string> not_a_plugin(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  Elf64_Ehdr header{};
  if (!in.read(reinterpret_cast<char*>(&header), sizeof header)) return std::nullopt;
  if (std::memcmp(header.e_ident, ELFMAG, SELFMAG) != 0 || header.e_ident[EI_CLASS] != ELFCLASS64 ||
      header.e_ident[EI_DATA] != ELFDATA2LSB)
    return std::nullopt;
  std::error_code ec;
  const std::uint64_t size = std::filesystem::file_size(file, ec);
  if (ec) return std::nullopt;
  const std::string refused = "not an aippms plugin: a shared object without the aippms plugin factory";
  auto past_end = [size](std::uint64_t offset, std::uint64_t length) { return offset > size || length > size - offset; };
  auto read_at = [&](std::uint64_t offset, std::uint64_t length, void* out) {
    if (past_end(offset, length)) return false;
    in.clear();
    in.seekg(static_cast<std::streamoff>(offset));
    return static_cast<bool>(in.read(static_cast<char*>(out), static_cast<std::streamsize>(length)));
  };
  if (header.e_shoff == 0 || header.e_shentsize != sizeof(Elf64_Shdr))
    return refused + " (it has no section headers to find its dynamic symbols in); not loaded";
  std::uint64_t count = header.e_shnum;
  if (count == 0) {  // extended numbering: the count is in section 0
    Elf64_Shdr first{};
    if (!read_at(header.e_shoff, sizeof first, &first)) return "truncated: its section headers are cut short";
    count = first.sh_size;
  }
  if (count > size / sizeof(Elf64_Shdr)) return "truncated: its section headers lie past the end of the file";
  std::vector<Elf64_Shdr> sections(count);
  if (!read_at(header.e_shoff, count * sizeof(Elf64_Shdr), sections.data()))
    return "truncated: its section headers are cut short";
  bool has_factory = false, has_tag = false;
  for (const Elf64_Shdr& table : sections) {
    if (table.sh_type != SHT_DYNSYM || table.sh_link >= count) continue;
    const Elf64_Shdr& names = sections[table.sh_link];
    // Checked before allocating: a hostile size must not become a huge allocation.
    if (past_end(table.sh_offset, table.sh_size) || past_end(names.sh_offset, names.sh_size))
      return "truncated: its dynamic symbol table lies past the end of the file";
    std::vector<Elf64_Sym> symbols(table.sh_size / sizeof(Elf64_Sym));
    std::string strings(names.sh_size, '\0');
    if (!read_at(table.sh_offset, symbols.size() * sizeof(Elf64_Sym), symbols.data()) ||
        !read_at(names.sh_offset, names.sh_size, strings.data()))
      return "truncated: its dynamic symbol table lies past the end of the file";
    for (const Elf64_Sym& symbol : symbols) {
      if (symbol.st_shndx == SHN_UNDEF || symbol.st_name >= strings.size()) continue;
      const char* name = strings.c_str() + symbol.st_name;  // strings ends in a NUL of its own
      has_factory |= std::strcmp(name, "aippms_plugin") == 0;
      has_tag |= std::strcmp(name, "aippms_abi_tag") == 0;
    }
  }
  if (has_factory && has_tag) return std::nullopt;
  return refused + fmt::format(" (its dynamic symbols lack {}; AIPPMS_PLUGIN missing); not loaded",
                               !has_factory && !has_tag ? "aippms_plugin and aippms_abi_tag"
                               : has_factory           ? "aippms_abi_tag"
                                                       : "aippms_plugin");
}

}  // namespace

void Registry::load_file(const std::filesystem::path& file) {
  auto diagnose = [&](std::string reason) { diagnostics_.push_back({file, std::move(reason)}); };
  if (!is_shared_object_name(file)) {
    diagnose("skipped: not a shared object (plugins are .so files)");
    return;
  }
  if (const auto problem = truncated_elf(file)) {
    diagnose(*problem);
    return;
  }
  if (const auto problem = not_a_plugin(file)) {
    diagnose(*problem);
    return;
  }
  boost::dll::shared_library library;
  try {
    library.load(file.string(), boost::dll::load_mode::rtld_lazy | boost::dll::load_mode::rtld_local);
  } catch (const std::exception& e) {
    diagnose(fmt::format("not a loadable shared object ({})", e.what()));
    return;
  }
  if (!library.has("aippms_abi_tag") || !library.has("aippms_plugin")) {
    diagnose("a shared object without the aippms plugin factory (AIPPMS_PLUGIN missing)");
    return;
  }
  // Plain data: reading it runs none of the plugin's code.
  const char* tag = &library.get<const char>("aippms_abi_tag");
  if (std::string(tag) != AIPPMS_ABI_TAG) {
    diagnose(fmt::format("built for ABI '{}', but this aippms is '{}'; rebuild the plugin", tag, AIPPMS_ABI_TAG));
    return;
  }
  PluginDescriptor descriptor;
  try {
    descriptor = library.get_alias<PluginDescriptor()>("aippms_plugin")();
  } catch (const std::exception& e) {
    diagnose(fmt::format("the plugin factory threw: {}", e.what()));
    return;
  }
  if (descriptor.name.empty()) {
    diagnose("the plugin descriptor has no name");
    return;
  }
  if (const PluginRecord* existing = find(descriptor.name)) {
    diagnose(fmt::format("ignored: the name '{}' is already taken by {}", descriptor.name, existing->file.string()));
    return;
  }
  keep_loaded(std::move(library));
  plugins_.push_back({std::move(descriptor), file});
}

const PluginRecord* Registry::find(const std::string& name) const {
  for (const auto& p : plugins_)
    if (p.descriptor.name == name) return &p;
  return nullptr;
}

const PluginRecord& Registry::require(const std::string& name, std::optional<PluginKind> kind) const {
  const PluginRecord* record = find(name);
  if (record && (!kind || record->descriptor.kind == *kind)) return *record;
  std::vector<std::string> names;
  for (const auto& p : plugins_)
    if (!kind || p.descriptor.kind == *kind) names.push_back(p.descriptor.name);
  const std::string what = kind ? fmt::format("unknown {}", to_string(*kind)) : std::string("unknown component");
  std::string message = fmt::format("{} '{}'", what, name);
  if (record) message += fmt::format(" ('{}' is a {})", name, to_string(record->descriptor.kind));
  const auto near = closest_names(name, names);
  if (!near.empty()) message += fmt::format("; closest: {}", fmt::join(near, ", "));
  else message += "; no plugins found (check --plugin-path or AIPPMS_PLUGIN_PATH)";
  throw UsageError(message);
}

std::vector<const PluginRecord*> Registry::of_kind(PluginKind kind) const {
  std::vector<const PluginRecord*> out;
  for (const auto& p : plugins_)
    if (p.descriptor.kind == kind) out.push_back(&p);
  return out;
}

std::vector<const PluginRecord*> listed_plugins(const Registry& registry, const std::optional<std::string>& kind) {
  std::vector<PluginKind> kinds{PluginKind::problem, PluginKind::belief, PluginKind::solver, PluginKind::rollout};
  if (kind) {
    auto it = std::find_if(kinds.begin(), kinds.end(), [&](PluginKind k) { return *kind == to_string(k); });
    if (it == kinds.end())
      throw UsageError(fmt::format("unknown kind '{}': expected one of problem, belief, solver, rollout", *kind));
    kinds = {*it};
  }
  std::vector<const PluginRecord*> listed;
  for (PluginKind k : kinds) {
    auto plugins = registry.of_kind(k);
    std::sort(plugins.begin(), plugins.end(),
              [](auto* a, auto* b) { return a->descriptor.name < b->descriptor.name; });
    listed.insert(listed.end(), plugins.begin(), plugins.end());
  }
  return listed;
}

}  // namespace aippms
