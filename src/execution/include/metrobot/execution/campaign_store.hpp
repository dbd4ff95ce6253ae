#pragma once
// The campaign store: the one resume protocol of every campaign command
// (`campaign run | resume`, `scan run`, `acoustic campaign`, `metrobot run`).
// A journal directory DIR holds
//   DIR/campaign.json   what the campaign is, written once (atomically) before
//                       its first event: {"format", "definition",
//                       "definition_hash" (SHA-256 of the definition's JSON
//                       text), and the caller's other record fields}
//   DIR/journal.jsonl   the events (journal.hpp)
//   DIR/data/           the device's files
// open_campaign(DIR, definition): a DIR without campaign.json starts the
// campaign (writes campaign.json, then opens the journal); the same
// definition (by hash) resumes it; another definition is refused, naming the
// definition keys that changed, and nothing in DIR is touched.
// A campaign made from files (a campaign YAML, its cell, URDF, meshes, a
// device's object mesh) has those files as its identity: open_campaign(DIR,
// inputs, start) records them hashed by content ("inputs", "inputs_hash")
// and alone decides: the same inputs resume the recorded campaign (start is
// not called: nothing is planned again), changed ones are refused naming
// each changed file (and a YAML's changed keys), a new DIR calls start() for
// the definition. reopen_campaign(DIR) does the same with the recorded
// files as they are now at their recorded paths (a file that is gone is
// fine: campaign.json keeps its copy or hash).
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/execution/journal.hpp"

namespace metrobot::exec {

/// How an input file's content is hashed and kept.
enum class InputKind {
  Yaml,    ///< by its data (canonical JSON: comments and formatting do not count); text kept
  Text,    ///< by its bytes; text kept when it is valid UTF-8 (a URDF)
  Binary,  ///< by its bytes only (a mesh)
};

/// One file a campaign is made from, as hashed when the campaign started
/// (recorded) or now.
struct InputFile {
  std::string role;  ///< what it is: "campaign", "cell", "robot", "true_robot", "mesh", "object", ...
  std::string path;  ///< absolute, normalised
  InputKind kind = InputKind::Binary;
  std::string sha256;               ///< content hash (see InputKind)
  std::optional<std::string> text;  ///< the copy campaign.json keeps (Yaml, Text)
  nlohmann::json to_json() const;   ///< {role, path, kind, sha256[, text]}
  /// json::exception on a missing key or wrong type; an entry without "kind"
  /// (older campaign.json) is Yaml for roles campaign and cell, else Text
  /// when it has a text, else Binary.
  static InputFile from_json(const nlohmann::json& j);
};
/// Reads and hashes `path` (InputError naming it when it cannot be read).
InputFile hash_input(const std::string& role, const std::string& path, InputKind kind);
/// SHA-256 of the roles and content hashes in order (not of the paths).
std::string inputs_hash(const std::vector<InputFile>& files);
/// One difference between recorded and current inputs.
struct InputChange {
  std::string file;   ///< the file's path
  std::string field;  ///< a YAML's first changed key, else the role
  std::string what;   ///< "cell file P changed (sha256 ...)", "campaign file P changed (a.b changed, c changed)", "mesh
                      ///< file P added"
};
/// The differences, pairing files by role in order; a YAML with both texts
/// names its changed keys (changed_keys of the canonical data).
std::vector<InputChange> input_changes(const std::vector<InputFile>& recorded, const std::vector<InputFile>& now);

struct StoreOptions {
  std::string format = "metrobot-campaign/2";        ///< campaign.json "format" of a new campaign (accepted on open)
  std::vector<std::string> accepted_formats;         ///< other formats open() and read accept (older versions)
  nlohmann::json record = nlohmann::json::object();  ///< other fields of a new campaign.json (ignored on resume)
  std::string field = "dir";                         ///< InputError field naming DIR (a CLI passes its flag)
  /// InputError field of a refusal (default "definition"), e.g. a command's
  /// own name for it.
  std::string refusal_field = "definition";
  /// The changes a refusal names (default: changed_keys(stored definition, new one)).
  std::function<std::vector<std::string>(const nlohmann::json& stored_record)> describe_changes;
};

struct OpenedCampaign {
  std::unique_ptr<Journal> journal;  ///< locked (one process per campaign), torn last line recovered
  bool resuming = false;             ///< DIR already held this definition
  std::vector<std::string> gone;     ///< reopen: recorded input files no longer there ("cell file P")
  nlohmann::json record;             ///< campaign.json as stored (new or recorded)
  std::string definition_hash;
};

/// InputError naming DIR/campaign.json when it is unreadable, not an object,
/// of an unknown format or does not match its own definition hash; when DIR
/// holds a journal with events but no campaign.json; or, on a changed
/// definition, "the campaign definition changed (<changes>)".
OpenedCampaign open_campaign(const std::string& dir, const nlohmann::json& definition,
                             const StoreOptions& options = {});

/// What start() gives for a new campaign: its definition and the other
/// fields of campaign.json.
struct NewCampaign {
  nlohmann::json definition;
  nlohmann::json record = nlohmann::json::object();
};
/// The campaign made from `inputs` (see the file comment): resumes when DIR
/// records the same inputs (by content), refuses with "the campaign
/// definition changed (<each changed file>)" (InputError naming the first
/// changed file and key; DIR untouched), or starts it with start()'s
/// definition, recording the inputs. InputError too when DIR's campaign
/// records no inputs (made another way). options.record is not used.
OpenedCampaign open_campaign(const std::string& dir, const std::vector<InputFile>& inputs,
                             const std::function<NewCampaign()>& start, const StoreOptions& options = {});
/// Re-opens DIR's campaign with its recorded input files hashed again at
/// their recorded paths: the same rules as open_campaign(dir, inputs, ...),
/// a file that is gone counting as unchanged (listed in OpenedCampaign::gone).
OpenedCampaign reopen_campaign(const std::string& dir, const StoreOptions& options = {});
/// The recorded inputs of a campaign.json (InputError naming the file and
/// "inputs" when they are missing or malformed).
std::vector<InputFile> recorded_inputs(const nlohmann::json& record, const std::string& dir);

/// True when DIR holds a campaign.json (the store's marker).
bool holds_campaign(const std::string& dir);
std::string campaign_record_path(const std::string& dir);
/// Reads and verifies DIR/campaign.json (format, definition hash) without
/// opening the journal: InputError naming the file when missing or corrupt.
nlohmann::json read_campaign_record(const std::string& dir, const StoreOptions& options = {});
/// SHA-256 of the definition's JSON text.
std::string definition_hash(const nlohmann::json& definition);
/// Dotted keys whose values differ between two JSON objects ("trajectory.radius";
/// arrays and scalars compare whole); "(everything)" when they are not objects.
std::vector<std::string> changed_keys(const nlohmann::json& before, const nlohmann::json& after);

}  // namespace metrobot::exec
