#include "lfd/server/routes.hpp"

#include <cctype>
#include <set>

#include "lfd/error.hpp"
#include "lfd/json.hpp"
#include "lfd/server/guard.hpp"

namespace lfd::server {

using nlohmann::json;

HttpResponse json_response(int status, const json& j) { return {status, "application/json", safe_dump(j)}; }

HttpResponse error_response(int status, const std::string& what, const json& detail) {
  json j = {{"error", what}};
  if (!detail.is_null()) j["detail"] = detail;
  return json_response(status, j);
}

json body_json(const HttpRequest& req) {
  try {
    return parse_json(req.body);
  } catch (const json::exception& e) {  // parse errors and out-of-range numbers (1e400)
    throw Error(std::string("malformed JSON: ") + e.what(), "a JSON object");
  }
}

RouteTable& RouteTable::add(const std::string& method, const std::string& path, const std::string& summary, Handler h, bool needs_token) {
  for (const auto& r : routes_)
    if (r.method == method && r.path == path) throw Error("route " + method + " " + path + " is added twice");
  routes_.push_back({method, path, summary, !path.empty() && path.back() == '/', needs_token, std::move(h)});
  return *this;
}

namespace {
bool matches(const RouteTable::Route& r, const std::string& path, std::string* rest) {
  if (!r.prefix) {
    if (path != r.path) return false;
    if (rest) rest->clear();
    return true;
  }
  if (path.size() <= r.path.size() || path.compare(0, r.path.size(), r.path) != 0) return false;
  if (rest) *rest = path.substr(r.path.size());
  return true;
}
}  // namespace

const RouteTable::Route* RouteTable::find(const std::string& method, const std::string& path, std::string* rest) const {
  for (const auto& r : routes_)
    if (r.method == method && matches(r, path, rest)) return &r;
  return nullptr;
}

HttpResponse RouteTable::dispatch(const HttpRequest& req, const std::string& path) const {
  std::string rest;
  if (const Route* r = find(req.method, path, &rest)) return r->handler(req, rest);
  json methods = json::array();
  for (const auto& r : routes_)
    if (matches(r, path, nullptr)) methods.push_back(r.method);
  if (!methods.empty()) return error_response(405, "method " + req.method + " is not served on " + req.path, {{"allow", methods}});
  json paths = json::array();
  for (const auto& r : routes_) {
    const std::string p = "/api/v1" + r.path + (r.prefix ? "{id}" : "");
    if (paths.empty() || paths.back() != p) paths.push_back(p);
  }
  return error_response(404, "no route " + req.method + " " + req.path, {{"paths", paths}});
}

bool RouteTable::needs_token(const std::string& method, const std::string& path) const {
  const Route* r = find(method, path);
  return !r || r->needs_token;
}

json RouteTable::list() const {
  json out = json::array();
  for (const auto& r : routes_)
    out.push_back({{"method", r.method}, {"path", "/api/v1" + r.path + (r.prefix ? "{id}" : "")}, {"summary", r.summary}, {"token", r.needs_token}});
  return out;
}

const char* api_schemas_json();  // generated from server/api/schemas.json (server/CMakeLists.txt)

const json& api_bodies() {
  static const json bodies = json::parse(api_schemas_json());
  return bodies;
}

namespace {

std::string route_key(const RouteTable::Route& r) { return r.method + " " + r.path; }

// A schema as bodies names it: a component's name, or a schema.
json schema_of(const json& s) { return s.is_string() ? json{{"$ref", "#/components/schemas/" + s.get<std::string>()}} : s; }

}  // namespace

std::vector<std::string> RouteTable::undescribed(const json& bodies) const {
  std::vector<std::string> out;
  const json routes = bodies.value("routes", json::object());
  std::set<std::string> keys;
  for (const auto& r : routes_) {
    keys.insert(route_key(r));
    if (!routes.contains(route_key(r))) out.push_back(route_key(r));
  }
  for (const auto& [key, _] : routes.items())
    if (!keys.count(key)) out.push_back(key + " (described, no such route)");
  return out;
}

json RouteTable::openapi(const std::string& title, const std::string& version, const json& bodies) const {
  const json error_schema = {{"type", "object"}, {"required", {"error"}},
                             {"properties", {{"error", {{"type", "string"}, {"description", "what was wrong"}}},
                                             {"detail", {{"description", "what would be accepted, or more about it"}}}}}};
  const json refused = {{"description", "refused: what was wrong and what would be accepted"},
                        {"content", {{"application/json", {{"schema", {{"$ref", "#/components/schemas/Error"}}}}}}}};
  json schemas = bodies.value("components", json::object());
  if (!schemas.contains("Error")) schemas["Error"] = error_schema;  // a table described by no bodies (tests)
  json paths = json::object();
  for (const auto& r : routes_) {
    const std::string path = r.path + (r.prefix ? "{rest}" : "");
    std::string method = r.method;
    for (auto& c : method) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    const json body = bodies.contains("routes") ? bodies["routes"].value(route_key(r), json::object()) : json::object();
    json answer = json::object();
    if (body.contains("response")) answer["application/json"] = {{"schema", schema_of(body["response"])}};
    // "media": another media type of the answer, or a list of them
    const json media = body.contains("media") ? (body["media"].is_array() ? body["media"] : json::array({body["media"]})) : json::array();
    std::string media_list;
    for (const auto& m : media) {
      answer[m.get<std::string>()] = json::object();
      media_list += (media_list.empty() ? "" : ", ") + m.get<std::string>();
    }
    if (answer.empty()) answer["application/json"] = json::object();
    json done = {{"description", body.value("media_when", std::string()).empty() ? "done" : "done; " + media_list + " when " +
                                                                                          body["media_when"].get<std::string>()},
                 {"content", answer}};
    json op = {{"summary", r.summary},
               {"operationId", method + path},
               {"responses", {{std::to_string(body.value("status", 200)), done}, {"default", refused}}}};
    for (char& c : op["operationId"].get_ref<std::string&>())
      if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    op["security"] = r.needs_token ? json::array({{{"token", json::array()}}}) : json::array();
    if (r.needs_token) op["responses"]["401"] = refused;
    if (r.prefix)
      op["parameters"] = json::array({{{"name", "rest"}, {"in", "path"}, {"required", true}, {"schema", {{"type", "string"}}},
                                      {"description", "what follows " + r.path + " (an id or name, and for some routes /action)"}}});
    if (body.contains("request_media"))
      op["requestBody"] = {{"required", true}, {"content", {{body["request_media"].get<std::string>(), json::object()}}}};
    else if (body.contains("request"))
      op["requestBody"] = {{"required", false}, {"content", {{"application/json", {{"schema", schema_of(body["request"])}}}}}};
    else if (r.method == "POST" || r.method == "PUT")
      op["requestBody"] = {{"required", false}, {"content", {{"application/json", json::object()}}}};
    paths[path][method] = std::move(op);
  }
  return {{"openapi", "3.0.3"},
          {"info", {{"title", title}, {"version", version}}},
          {"servers", json::array({{{"url", "/api/v1"}}})},
          {"components", {{"securitySchemes", {{"token", {{"type", "http"}, {"scheme", "bearer"},
                                                          {"description", "the server's token (<data-dir>/token, and in the URL it prints)"}}}}},
                          {"schemas", schemas}}},
          {"paths", paths}};
}

}  // namespace lfd::server
