#include "metrobot/report/html.hpp"

#include <cctype>

#include "metrobot/report/svg.hpp"

namespace metrobot::report {

HtmlReport::HtmlReport(std::string title) : title_(std::move(title)) {}

void HtmlReport::heading(const std::string& t, int level) {
  // An anchor per heading (report.html#calibration-accuracy) so that a section
  // can be linked to, and screenshotted by the render test.
  std::string slug;
  for (char c : t) {
    if (std::isalnum(static_cast<unsigned char>(c)))
      slug += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    else if (!slug.empty() && slug.back() != '-')
      slug += '-';
  }
  while (!slug.empty() && slug.back() == '-') slug.pop_back();
  if (slug.empty() || std::isdigit(static_cast<unsigned char>(slug[0]))) slug = "s-" + slug;
  const std::string base = slug;
  for (int k = 2; ids_.count(slug); ++k) slug = base + "-" + std::to_string(k);
  ids_.insert(slug);
  body_ += "<h" + std::to_string(level) + " id=\"" + slug + "\">" + escape(t) + "</h" + std::to_string(level) + ">\n";
}
void HtmlReport::paragraph(const std::string& t) { body_ += "<p>" + escape(t) + "</p>\n"; }
void HtmlReport::raw(const std::string& h) { body_ += h; }
void HtmlReport::note(const std::string& t) { body_ += "<div class=\"note\">" + escape(t) + "</div>\n"; }
void HtmlReport::table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows) {
  body_ += "<table><tr>";
  for (const auto& h : header) body_ += "<th>" + escape(h) + "</th>";
  body_ += "</tr>\n";
  for (const auto& r : rows) {
    body_ += "<tr>";
    for (const auto& c : r) body_ += "<td>" + escape(c) + "</td>";
    body_ += "</tr>\n";
  }
  body_ += "</table>\n";
}
void HtmlReport::figure(const std::string& svg, const std::string& caption) {
  body_ += "<figure>" + svg + "<figcaption>" + escape(caption) + "</figcaption></figure>\n";
}

std::string HtmlReport::str() const {
  return "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" + escape(title_) +
         "</title>\n<style>body{font-family:Helvetica,Arial,sans-serif;max-width:1000px;margin:2em auto;"
         "color:#222;line-height:1.4}table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;"
         "padding:3px 8px;text-align:right}th{background:#f3f3f3}figure{margin:1em 0}figcaption{color:#555;"
         "font-size:90%}.note{background:#fff8e1;border-left:4px solid #f0b400;padding:6px 10px;margin:1em 0}"
         "</style></head><body>\n<h1>" +
         escape(title_) + "</h1>\n" + body_ + "</body></html>\n";
}

}  // namespace metrobot::report
