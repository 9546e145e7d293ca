// httplib-free request/response types, so routes can be written and tested without sockets and
// without including httplib.h (which also breaks Eigen through <resolv.h>).
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

namespace server {

struct HttpRequest {
  std::string method;  // "GET", "POST", ...
  std::string path;    // without the query string
  std::map<std::string, std::string> query;
  std::map<std::string, std::string> headers;  // lower-case names
  std::vector<std::string> path_params;        // the {id} parts of the route pattern, in order
  std::string body;
  std::string remote_addr;

  bool HasQuery(const std::string& key) const { return query.count(key) != 0; }
  std::string Query(const std::string& key, const std::string& fallback = "") const {
    auto it = query.find(key);
    return it == query.end() ? fallback : it->second;
  }
  std::string Header(const std::string& lower_name) const {
    auto it = headers.find(lower_name);
    return it == headers.end() ? "" : it->second;
  }
};

struct HttpResponse {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::map<std::string, std::string> headers;
};

using HttpHandler = std::function<void(const HttpRequest&, HttpResponse*)>;

struct Route {
  std::string method;
  std::string pattern;  // e.g. "/api/v1/runs/{id}/metrics"; {name} matches one path segment
  HttpHandler handler;
  bool mutating = false;  // needs the bearer token when the server has one
  std::string summary;    // one line, for the route listing
  // Called by a job that runs elsewhere, with its own token (the handler checks it); the admin
  // token is neither needed nor accepted.
  bool job_token = false;
};

}  // namespace server
