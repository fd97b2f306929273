// The front end of `dexpbd report`, embedded at build time (apps/report/report.cmake generates
// report_assets.cpp from apps/report/src and the npm-vendored library bundle).
#pragma once

#include <string>

namespace dexpbd::app {

struct ReportAssets {
  std::string html_template;  ///< apps/report/src/template.html with @NAME@ placeholders
  std::string bundle_js;      ///< esbuild bundle of src/main.js + three, uPlot, cytoscape
  std::string report_css;     ///< apps/report/src/report.css
  std::string uplot_css;      ///< uPlot's stylesheet
  std::string libraries;      ///< "three 0.187.0, uplot 1.6.32, ..." (the installed versions)
};

const ReportAssets& report_assets();

}  // namespace dexpbd::app
