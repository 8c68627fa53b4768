#include "qservo/dds/ros_names.hpp"

#include <charconv>

namespace qservo::ros {
namespace {

bool is_letter(char c) noexcept { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); }
bool is_digit(char c) noexcept { return c >= '0' && c <= '9'; }

}  // namespace

Expected<std::string> check_namespace(std::string_view ns) {
  if (ns.empty()) return fail("is empty");
  if (ns.front() == '/') return fail("starts with '/' (give it without the leading '/')");
  if (ns.back() == '/') return fail("ends with '/'");
  if (ns.find("//") != std::string_view::npos) return fail("has an empty token ('//')");
  if (ns.find("__") != std::string_view::npos) return fail("has '__' (ROS 2 reserves it)");
  bool token_start = true;
  for (std::size_t i = 0; i < ns.size(); ++i) {
    const char c = ns[i];
    if (c == '/') {
      token_start = true;
      continue;
    }
    if (token_start && is_digit(c))
      return fail("has a token starting with a digit at character " + std::to_string(i + 1));
    if (!is_letter(c) && !is_digit(c) && c != '_')
      return fail(std::string("has '") + c + "' at character " + std::to_string(i + 1) +
                  " (ROS names allow letters, digits, '_' and '/')");
    token_start = false;
  }
  return std::string(ns);
}

std::string namespace_from_device_name(std::string_view device_name) {
  std::string ns;
  ns.reserve(device_name.size() + 1);
  for (const char c : device_name) {
    const char mapped = is_letter(c) || is_digit(c) ? c : '_';
    if (mapped == '_' && !ns.empty() && ns.back() == '_') continue;
    if (ns.empty() && is_digit(mapped)) ns.push_back('_');
    ns.push_back(mapped);
  }
  return ns.empty() ? std::string("qservo") : ns;
}

std::string topic_name(std::string_view ns, std::string_view leaf) {
  std::string t = "rt/";
  t.append(ns).append("/").append(leaf);
  return t;
}

std::string base_frame(std::string_view ns) { return std::string(ns) + "/base"; }

std::string namespace_user_data(std::string_view ns) {
  return std::string(kNamespaceUserDataKey) + std::string(ns) + ";";
}

std::string namespace_from_user_data(std::string_view user_data) {
  const std::size_t at = user_data.find(kNamespaceUserDataKey);
  if (at == std::string_view::npos) return {};
  const std::size_t from = at + kNamespaceUserDataKey.size();
  const std::size_t end = user_data.find(';', from);
  return std::string(user_data.substr(from, end == std::string_view::npos ? std::string_view::npos : end - from));
}

Expected<std::uint32_t> domain_id_from_env(const char* value) {
  if (value == nullptr || *value == '\0') return std::uint32_t{0};
  const std::string_view text(value);
  std::uint32_t id = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), id);
  if (ec != std::errc{} || end != text.data() + text.size() || id > kMaxDomainId)
    return fail_at("ROS_DOMAIN_ID", "must be a whole number from 0 to " + std::to_string(kMaxDomainId) + ", not '" +
                                        std::string(text) + "'");
  return id;
}

}  // namespace qservo::ros
