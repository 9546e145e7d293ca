// The route table driven without a socket: a request matched to its route as the server matches
// them (path pattern, then method), for tests of ApiRoutes.
#pragma once

#include <algorithm>
#include <map>
#include <regex>
#include <string>
#include <vector>

#include "server/http/http_server.h"

namespace testutil {

using server::HttpRequest;
using server::HttpResponse;
using server::Route;

// "GET /api/v1/runs?kind=x" -> the response of the route that pattern and method match, or a
// 404 / 405 as the server answers paths and methods it does not have.
// `headers` by lower-case name, as the server passes them to routes.
inline HttpResponse CallRoute(const std::vector<Route>& routes, const std::string& method,
                              const std::string& target, const std::string& body = "",
                              const std::map<std::string, std::string>& headers = {}) {
  HttpRequest req;
  req.method = method;
  req.body = body;
  req.headers = headers;
  const size_t q = target.find('?');
  req.path = target.substr(0, q);
  if (q != std::string::npos) {
    std::string rest = target.substr(q + 1);
    for (size_t start = 0; start <= rest.size();) {
      const size_t amp = std::min(rest.find('&', start), rest.size());
      const std::string pair = rest.substr(start, amp - start);
      const size_t eq = pair.find('=');
      if (!pair.empty())
        req.query[pair.substr(0, eq)] = eq == std::string::npos ? "" : pair.substr(eq + 1);
      start = amp + 1;
    }
  }
  HttpResponse res;
  bool path_known = false;
  for (const Route& r : routes) {
    const std::regex pattern(
        std::regex_replace(r.pattern, std::regex(R"(\{[a-z_]+\})"), "([^/]+)"));
    std::smatch m;
    if (!std::regex_match(req.path, m, pattern)) continue;
    path_known = true;
    if (r.method != method) continue;
    for (size_t i = 1; i < m.size(); ++i) req.path_params.push_back(m[i]);
    r.handler(req, &res);
    return res;
  }
  res.status = path_known ? 405 : 404;
  return res;
}

}  // namespace testutil
