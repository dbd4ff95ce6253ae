#pragma once
// A self-contained HTML report (inline CSS and SVG, no external assets).
#include <set>
#include <string>
#include <vector>

namespace metrobot::report {

class HtmlReport {
 public:
  explicit HtmlReport(std::string title);
  void heading(const std::string& text, int level = 2);
  void paragraph(const std::string& text);  ///< escaped
  void raw(const std::string& html);        ///< inserted as is (SVG, tables)
  void table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows);
  void figure(const std::string& svg, const std::string& caption);
  void note(const std::string& text);  ///< highlighted box
  std::string str() const;
  /// The content added so far, without page head and title (for embedding in another report).
  const std::string& body() const { return body_; }

 private:
  std::string title_, body_;
  std::set<std::string> ids_;  ///< heading anchors already used
};

}  // namespace metrobot::report
