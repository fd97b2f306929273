// `dexpbd report`: the self-contained HTML page (template + inlined bundle, styles and data).
#pragma once

#include <string>

#include "dexpbd/core/json_io.hpp"

namespace dexpbd::app {

/// The page: the embedded template with the library bundle, the styles and `data` (the
/// collect_report_data JSON, escaped for a <script> element) inlined. Needs no network.
std::string render_report_html(const core::Json& data, const std::string& title);

/// The vendored libraries and their versions ("three 0.187.0, ...").
const std::string& report_libraries();

}  // namespace dexpbd::app
