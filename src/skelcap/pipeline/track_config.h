// The options of `skelcap track` as named keys: one table binds each key
// ("section.name") to a field of TrackOptions, so that the command line
// (--section.name VALUE), the TOML config file ([section] name = VALUE) and
// --print-config all use the same names, defaults and help.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "skelcap/pipeline/track.h"

namespace skelcap {

struct ConfigEntry {
  std::string section;  // TOML table, e.g. "hull"
  std::string name;     // key in the table, e.g. "polar_bins"
  std::string help;     // meaning and unit
  enum class Type { kDouble, kInt, kBool, kString, kChoice } type = Type::kDouble;
  std::vector<std::string> choices;      // kChoice
  std::function<std::string()> get;      // the current value as text
  // Sets the value from text; throws skelcap::Error("... is not a number") etc.
  std::function<void(const std::string&)> set;
  std::string Key() const { return section + "." + name; }
};

// The entries bound to the fields of *options (which must outlive them).
std::vector<ConfigEntry> TrackConfigEntries(TrackOptions* options);

// Applies a TOML config file. Throws skelcap::Error naming the file and the
// key for an unknown section or key, a value of the wrong type, or a value the
// option rejects; then runs options->Check() and names the file if it fails.
void LoadTrackConfig(const std::filesystem::path& file, TrackOptions* options);
// Same, from text; `source` names it in errors.
void LoadTrackConfigString(const std::string& text, const std::string& source,
                           TrackOptions* options);

// The effective configuration as a TOML file with every key and its help.
std::string TrackConfigToml(const TrackOptions& options);

}  // namespace skelcap
