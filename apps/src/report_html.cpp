// `dexpbd report`: the HTML page from the embedded template (report_html.hpp).
#include "report_html.hpp"

#include <map>
#include <stdexcept>

#include "report_assets.hpp"

namespace dexpbd::app {
namespace {

std::string escape_html(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

/// JSON for a <script type="application/json"> element: '<' only occurs inside JSON strings,
/// where \u003c is the same character, so no "</script>" or "<!--" can end the element early.
std::string script_safe_json(const core::Json& data) {
  const std::string text = data.dump(-1, ' ', false, core::Json::error_handler_t::replace);
  std::string out;
  out.reserve(text.size() + text.size() / 50);
  for (char c : text) {
    if (c == '<') {
      out += "\\u003c";
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace

const std::string& report_libraries() { return report_assets().libraries; }

std::string render_report_html(const core::Json& data, const std::string& title) {
  const ReportAssets& a = report_assets();
  const std::map<std::string, std::string> values = {
      {"TITLE", escape_html(title)},
      {"VERSION", escape_html(std::string(DEXPBD_VERSION) + " (" + a.libraries + ")")},
      {"UPLOT_CSS", a.uplot_css},
      {"REPORT_CSS", a.report_css},
      {"BUNDLE_JS", a.bundle_js},
      {"DATA", script_safe_json(data)},
  };
  // One pass over the template: inserted text is never scanned for placeholders.
  const std::string& t = a.html_template;
  std::string out;
  out.reserve(t.size() + a.bundle_js.size() + values.at("DATA").size() + 100000);
  std::size_t pos = 0;
  while (pos < t.size()) {
    const std::size_t at = t.find('@', pos);
    if (at == std::string::npos) {
      out.append(t, pos, std::string::npos);
      break;
    }
    const std::size_t end = t.find('@', at + 1);
    if (end != std::string::npos) {
      const auto it = values.find(t.substr(at + 1, end - at - 1));
      if (it != values.end()) {
        out.append(t, pos, at - pos);
        out += it->second;
        pos = end + 1;
        continue;
      }
    }
    out.append(t, pos, at + 1 - pos);
    pos = at + 1;
  }
  return out;
}

}  // namespace dexpbd::app
