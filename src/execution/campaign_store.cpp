#include "metrobot/execution/campaign_store.hpp"

#include <algorithm>
#include <filesystem>
#include <set>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/hash.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace metrobot::exec {

namespace {

void collect_changes(const json& a, const json& b, const std::string& prefix, std::vector<std::string>& out) {
  if (a == b) return;
  if (!a.is_object() || !b.is_object()) {
    out.push_back(prefix.empty() ? "(everything)" : prefix);
    return;
  }
  std::set<std::string> keys;
  for (auto it = a.begin(); it != a.end(); ++it) keys.insert(it.key());
  for (auto it = b.begin(); it != b.end(); ++it) keys.insert(it.key());
  for (const auto& k : keys) {
    const std::string name = prefix.empty() ? k : prefix + "." + k;
    if (!a.contains(k) || !b.contains(k)) {
      out.push_back(name + (a.contains(k) ? " (removed)" : " (added)"));
      continue;
    }
    collect_changes(a[k], b[k], name, out);
  }
}

bool journal_has_events(const std::string& dir) {
  std::error_code ec;
  const fs::path j = fs::path(dir) / "journal.jsonl";
  return fs::exists(j, ec) && !Journal::read(dir).empty();
}

}  // namespace

std::string campaign_record_path(const std::string& dir) { return (fs::path(dir) / "campaign.json").string(); }

bool holds_campaign(const std::string& dir) {
  std::error_code ec;
  return fs::exists(campaign_record_path(dir), ec);
}

std::string definition_hash(const json& definition) { return sha256_hex(definition.dump()); }

std::vector<std::string> changed_keys(const json& before, const json& after) {
  std::vector<std::string> out;
  collect_changes(before, after, "", out);
  return out;
}

json read_campaign_record(const std::string& dir, const StoreOptions& options) {
  const std::string path = campaign_record_path(dir);
  if (!holds_campaign(dir))
    throw InputError(dir, 0, options.field,
                     "holds no campaign (no campaign.json); start one with `metrobot campaign run`");
  json c;
  try {
    c = json::parse(read_text_file(path));
  } catch (const json::exception& e) {
    throw InputError(path, 0, "", std::string("corrupt campaign file: ") + e.what());
  }
  if (!c.is_object()) throw InputError(path, 0, "", "corrupt campaign file: not a JSON object");
  std::string key = "format";
  try {
    const std::string format = c.at("format").get<std::string>();
    const auto& ok = options.accepted_formats;
    if (format != options.format && std::find(ok.begin(), ok.end(), format) == ok.end())
      throw InputError(path, 0, "format", "unsupported campaign file format", format);
    key = "definition";
    if (definition_hash(c.at("definition")) != c.at("definition_hash").get<std::string>())
      throw InputError(path, 0, "definition_hash", "campaign.json does not match its own hash (corrupt)");
  } catch (const json::exception& e) {
    throw InputError(path, 0, key, std::string("corrupt campaign file: missing key or wrong type (") + e.what() + ")");
  }
  return c;
}

namespace {

[[noreturn]] void refuse(const std::string& file, const std::string& field, const std::string& what,
                         const StoreOptions& options) {
  throw InputError(file, 0, field,
                   "the campaign definition changed (" +
                       (what.empty() ? std::string("definition hash differs") : what) +
                       "): restore it, or start a new campaign in another directory");
}

/// Writes campaign.json for a new campaign (one atomic write: the definition
/// and the caller's record are durable before the first event).
void refuse_orphan_journal(const std::string& dir, const StoreOptions& options) {
  if (journal_has_events(dir))
    throw InputError((fs::path(dir) / "journal.jsonl").string(), 0, "campaign.json",
                     "the journal has events but there is no campaign.json (written by an older metrobot, or "
                     "damaged); use another directory");
}

void start_new(const std::string& dir, OpenedCampaign& o, json record, const json& definition,
               const StoreOptions& options) {
  refuse_orphan_journal(dir, options);
  ensure_directory(dir, options.field);
  o.record = std::move(record);
  o.record["format"] = options.format;
  o.record["definition"] = definition;
  o.record["definition_hash"] = o.definition_hash;
  write_file_atomic(campaign_record_path(dir), o.record.dump(1) + "\n");
}

/// Refuses when the recorded inputs differ from `inputs`.
void check_inputs(const std::string& dir, const json& record, const std::vector<InputFile>& inputs,
                  const StoreOptions& options) {
  const auto recorded = recorded_inputs(record, dir);  // InputError when the record has none
  if (inputs_hash(inputs) == record.at("inputs_hash").get<std::string>()) return;
  auto changes = input_changes(recorded, inputs);
  if (changes.empty()) changes.push_back({campaign_record_path(dir), "inputs_hash", "inputs hash differs"});
  std::string what;
  for (const auto& c : changes) what += (what.empty() ? "" : "; ") + c.what;
  refuse(changes.front().file, changes.front().field, what, options);
}

}  // namespace

std::vector<InputFile> recorded_inputs(const json& record, const std::string& dir) {
  std::vector<InputFile> out;
  try {
    (void)record.at("inputs_hash").get<std::string>();
    for (const auto& f : record.at("inputs")) out.push_back(InputFile::from_json(f));
  } catch (const std::exception& e) {
    throw InputError(campaign_record_path(dir), 0, "inputs",
                     std::string("corrupt campaign file: missing key or wrong type (") + e.what() + ")");
  }
  return out;
}

OpenedCampaign open_campaign(const std::string& dir, const json& definition, const StoreOptions& options) {
  OpenedCampaign o;
  o.definition_hash = definition_hash(definition);
  if (holds_campaign(dir)) {
    o.record = read_campaign_record(dir, options);
    if (o.record.at("definition_hash").get<std::string>() != o.definition_hash) {
      const auto changes = options.describe_changes ? options.describe_changes(o.record)
                                                    : changed_keys(o.record.at("definition"), definition);
      std::string what;
      for (const auto& c : changes) what += (what.empty() ? "" : ", ") + c;
      refuse(campaign_record_path(dir), options.refusal_field, what, options);
    }
    o.resuming = true;
  } else {
    start_new(dir, o, options.record, definition, options);
  }
  o.journal = std::make_unique<Journal>(dir, options.field);
  return o;
}

OpenedCampaign open_campaign(const std::string& dir, const std::vector<InputFile>& inputs,
                             const std::function<NewCampaign()>& start, const StoreOptions& options) {
  OpenedCampaign o;
  if (holds_campaign(dir)) {
    o.record = read_campaign_record(dir, options);
    check_inputs(dir, o.record, inputs, options);
    o.definition_hash = o.record.at("definition_hash").get<std::string>();
    o.resuming = true;
  } else {
    refuse_orphan_journal(dir, options);  // before start(), which may plan for minutes
    MB_DEMAND(bool(start), "open_campaign: a new campaign needs start()");
    NewCampaign n = start();
    o.definition_hash = definition_hash(n.definition);
    json files = json::array();
    for (const auto& f : inputs) files.push_back(f.to_json());
    n.record["inputs"] = files;
    n.record["inputs_hash"] = inputs_hash(inputs);
    start_new(dir, o, std::move(n.record), n.definition, options);
  }
  o.journal = std::make_unique<Journal>(dir, options.field);
  return o;
}

OpenedCampaign reopen_campaign(const std::string& dir, const StoreOptions& options) {
  const json record = read_campaign_record(dir, options);
  std::vector<InputFile> now;
  std::vector<std::string> gone;
  for (const auto& f : recorded_inputs(record, dir)) {
    std::error_code ec;
    if (!fs::is_regular_file(f.path, ec)) {
      gone.push_back(f.role + " file " + f.path);
      now.push_back(f);
    } else {
      now.push_back(hash_input(f.role, f.path, f.kind));
    }
  }
  OpenedCampaign o = open_campaign(dir, now, nullptr, options);
  o.gone = std::move(gone);
  return o;
}

}  // namespace metrobot::exec
