// Uses the installed view component (depthnav::view): the page it serves, and a server on a free
// port of 127.0.0.1, started and stopped. Exit 0 and one line when all of it works.
#include <cstdio>
#include <string>

#include "depthnav/view.hpp"

int main() {
  const std::string page = depthnav::view_page_html();
  depthnav::ViewServer server(depthnav::ViewAssets{"/* three */", "/* controls */"});
  server.start(0);
  const bool listening = server.port() > 0;
  server.stop();
  std::printf("consumer_view: page %zu bytes, served on port %s\n", page.size(),
              listening ? "yes" : "no");
  return page.find("<html") != std::string::npos && listening ? 0 : 1;
}
