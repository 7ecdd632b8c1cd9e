// The view page's embedded script and style (not public API).
#pragma once
#include <string_view>

namespace depthnav {

std::string_view view_script_js();
std::string_view view_style_css();

}  // namespace depthnav
