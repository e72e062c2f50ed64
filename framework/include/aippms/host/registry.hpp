#pragma once
// The plugin registry: scans plugin folders, checks each file, keeps the good plugins and a one-line
// diagnostic per bad file. Loaded libraries are never unloaded (see docs/architecture.md).
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "aippms/core/plugin.hpp"

namespace aippms {

struct PluginDiagnostic {
  std::filesystem::path file;
  std::string reason;
  std::string line() const { return file.string() + ": " + reason; }
};

class AIPPMS_API Registry {
 public:
  // The default search path: the plugin folder next to libaippms (build or install layout), then the
  // folders of AIPPMS_PLUGIN_PATH (colon-separated), then `extra` (from --plugin-path), in that order.
  static std::vector<std::filesystem::path> default_search_path(const std::vector<std::filesystem::path>& extra);

  Registry() = default;
  explicit Registry(const std::vector<std::filesystem::path>& folders) { scan(folders); }
  // Loads every plugin in the folders (not recursive). Never throws for a bad file: it becomes a diagnostic.
  void scan(const std::vector<std::filesystem::path>& folders);

  const std::vector<PluginRecord>& plugins() const { return plugins_; }
  const std::vector<PluginDiagnostic>& diagnostics() const { return diagnostics_; }
  const PluginRecord* find(const std::string& name) const;
  // find() or a UsageError "unknown <kind> 'name'" with the closest names; kind may be empty for any.
  const PluginRecord& require(const std::string& name, std::optional<PluginKind> kind = std::nullopt) const;
  std::vector<const PluginRecord*> of_kind(PluginKind kind) const;

 private:
  void load_file(const std::filesystem::path& file);
  std::vector<PluginRecord> plugins_;
  std::vector<PluginDiagnostic> diagnostics_;
};

// The plugins `aippms list [--kind K]` lists: of every kind (problem, belief, solver, rollout) or of `kind`,
// by kind then name. UsageError for an unknown kind.
AIPPMS_API std::vector<const PluginRecord*> listed_plugins(const Registry& registry,
                                                           const std::optional<std::string>& kind);

// Names in `candidates` closest to `name` (edit distance), for "did you mean" messages.
AIPPMS_API std::vector<std::string> closest_names(const std::string& name, const std::vector<std::string>& candidates,
                                                  std::size_t how_many = 3);

}  // namespace aippms
