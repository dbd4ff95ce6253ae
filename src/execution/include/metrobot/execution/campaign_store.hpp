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
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/execution/journal.hpp"

namespace metrobot::exec {

struct StoreOptions {
  std::string format = "metrobot-campaign/2";  ///< campaign.json "format" of a new campaign (accepted on open)
  std::vector<std::string> accepted_formats;   ///< other formats open() and read accept (older versions)
  nlohmann::json record = nlohmann::json::object();  ///< other fields of a new campaign.json (ignored on resume)
  std::string flag = "--journal";                    ///< how the user named DIR (messages)
  /// InputError field of a refusal (default "definition"), e.g. a command's
  /// own name for it.
  std::string refusal_field = "definition";
  /// The changes a refusal names (default: changed_keys(stored definition, new one)).
  std::function<std::vector<std::string>(const nlohmann::json& stored_record)> describe_changes;
};

struct OpenedCampaign {
  std::unique_ptr<Journal> journal;       ///< locked (one process per campaign), torn last line recovered
  bool resuming = false;                  ///< DIR already held this definition
  nlohmann::json record;                  ///< campaign.json as stored (new or recorded)
  std::string definition_hash;
};

/// InputError naming DIR/campaign.json when it is unreadable, not an object,
/// of an unknown format or does not match its own definition hash; when DIR
/// holds a journal with events but no campaign.json; or, on a changed
/// definition, "the campaign definition changed (<changes>)".
OpenedCampaign open_campaign(const std::string& dir, const nlohmann::json& definition,
                             const StoreOptions& options = {});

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
