#pragma once
// `metrobot campaign run | resume | status`: durable measurement campaigns in
// a journal directory DIR, a campaign store (execution/campaign_store.hpp).
// The stages are pipelines' (campaign_config/plan/run.hpp); the jobs read the
// user's YAML and DIR.
#include <atomic>
#include <map>
#include <string>

#include "metrobot/pipelines/campaign_run.hpp"

namespace metrobot::jobs {

/// The campaign YAML's sections, checked (InputError file:line:key);
/// `device_line`: where `device:` is (0: absent).
pipelines::CampaignConfig read_campaign_config(const std::string& path, int* device_line = nullptr);
/// From the text (resume reads the copy kept in campaign.json).
/// `device_files` replaces device keys naming files (key -> path): resume
/// points a device at the copy of a file that is gone.
pipelines::CampaignConfig read_campaign_config_text(const std::string& text, const std::string& path,
                                                    int* device_line = nullptr,
                                                    const std::map<std::string, std::string>& device_files = {});

/// `campaign run CONFIG --journal DIR`: a DIR with the same inputs resumes.
pipelines::CampaignRunSummary campaign_run(const std::string& config_path, const std::string& journal_dir,
                                           const std::atomic<bool>* stop_flag = nullptr);
/// `campaign resume --journal DIR`: from the stored plan and copies.
pipelines::CampaignRunSummary campaign_resume(const std::string& journal_dir,
                                              const std::atomic<bool>* stop_flag = nullptr);
/// `campaign status --journal DIR [--json]`.
pipelines::CampaignStatus campaign_status(const std::string& journal_dir);

}  // namespace metrobot::jobs
