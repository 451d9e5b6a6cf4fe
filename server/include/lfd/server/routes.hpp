#pragma once
// The REST API as data: each route's method, path under /api/v1 (exact, or a prefix when it ends in
// '/'), one line of what it does, and its handler. App builds its table once, from the backend it runs
// (the embedded world's /sim routes, or lfd-sim-ros's over ROS); dispatch is a pure function of the
// request and the table (tested without sockets): 404 names the paths served, 405 the methods a path
// takes. Errors everywhere are {"error", "detail"}, made by error_response() (the transport's too).
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace lfd::server {

struct HttpRequest {
  std::string method, path, query, authorization, body;
  std::string host, origin;  // the Host and Origin headers ("" when absent)
};

struct HttpResponse {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
};

/// A JSON answer (invalid UTF-8 in it is replaced, never thrown).
[[nodiscard]] HttpResponse json_response(int status, const nlohmann::json& j);
/// {"error": what, "detail": detail} (detail left out when null).
[[nodiscard]] HttpResponse error_response(int status, const std::string& what, const nlohmann::json& detail = nullptr);
/// The request's body as JSON; lfd::Error (a 400) when it is not (parse errors, 1e400).
[[nodiscard]] nlohmann::json body_json(const HttpRequest& req);

/// The REST API's bodies: server/api/schemas.json, compiled in (parsed once).
[[nodiscard]] const nlohmann::json& api_bodies();

class RouteTable {
 public:
  /// rest: what follows a prefix route's path ("" for an exact one).
  using Handler = std::function<HttpResponse(const HttpRequest& req, const std::string& rest)>;
  struct Route {
    std::string method, path, summary;
    bool prefix = false;      // path ends in '/': every path below it
    bool needs_token = true;  // false: public (GET /health only)
    Handler handler;
  };

  /// Add a route; a path ending in '/' is a prefix. Throws lfd::Error for a method and path given twice.
  RouteTable& add(const std::string& method, const std::string& path, const std::string& summary, Handler h, bool needs_token = true);

  /// The route for a method and a path under /api/v1 (nullptr: none). rest: as for Handler.
  [[nodiscard]] const Route* find(const std::string& method, const std::string& path, std::string* rest = nullptr) const;
  /// Run the route's handler, or 404 (detail: the paths served) / 405 (detail: the methods the path takes).
  [[nodiscard]] HttpResponse dispatch(const HttpRequest& req, const std::string& path) const;
  /// Whether a request needs the token (unknown paths do: nothing is said to a client without one).
  [[nodiscard]] bool needs_token(const std::string& method, const std::string& path) const;
  /// [{"method", "path", "summary", "token"}] in the order added.
  [[nodiscard]] nlohmann::json list() const;
  /// The same table as an OpenAPI 3.0 document (GET /api/v1/openapi.json): a path per route (a prefix
  /// route as PATH{rest}, rest being what its summary says follows), its summary, the bearer token where
  /// needed, the {"error", "detail"} of every refusal, and from bodies (api_bodies()'s format: components
  /// and, per "METHOD /path", the request's and the answer's schema, status and media types) what each
  /// route takes and answers; a route bodies does not describe answers JSON of any shape.
  [[nodiscard]] nlohmann::json openapi(const std::string& title, const std::string& version,
                                       const nlohmann::json& bodies = nlohmann::json::object()) const;
  /// "METHOD /path" of every route bodies does not describe, and of every description without a route.
  [[nodiscard]] std::vector<std::string> undescribed(const nlohmann::json& bodies) const;
  [[nodiscard]] const std::vector<Route>& routes() const { return routes_; }

 private:
  std::vector<Route> routes_;
};

}  // namespace lfd::server
