// A tiny XML reader for the figure tests: enough to prove an SVG is well-formed (one root,
// balanced tags, quoted attributes, no raw '<' or stray '&' in text or values) and to find
// its elements by tag and class. Not a general XML parser: no CDATA, comments or DTDs.
#pragma once

#include <cctype>
#include <map>
#include <string>
#include <vector>

namespace figures_test {

struct XmlElement {
  std::string tag;
  std::map<std::string, std::string> attrs;  // unescaped values
  std::string text;                          // unescaped direct text
  int depth = 0;
  // `c` may be several classes in their written order ("seg agent0").
  bool HasClass(const std::string& c) const {
    auto it = attrs.find("class");
    if (it == attrs.end()) return false;
    const std::string padded = " " + it->second + " ";
    return padded.find(" " + c + " ") != std::string::npos;
  }
  double Num(const std::string& name) const { return std::stod(attrs.at(name)); }
};

struct XmlDoc {
  bool ok = false;
  std::string error;
  std::vector<XmlElement> elements;  // document order
  std::vector<const XmlElement*> Find(const std::string& tag, const std::string& cls = "") const {
    std::vector<const XmlElement*> out;
    for (const XmlElement& e : elements)
      if (e.tag == tag && (cls.empty() || e.HasClass(cls))) out.push_back(&e);
    return out;
  }
};

// Replaces the five predefined entities and numeric references (ASCII only); false on a bare
// '&' or an unknown entity.
inline bool Unescape(const std::string& in, std::string* out) {
  out->clear();
  for (size_t i = 0; i < in.size(); ++i) {
    if (in[i] == '<') return false;
    if (in[i] != '&') {
      *out += in[i];
      continue;
    }
    const size_t semi = in.find(';', i);
    if (semi == std::string::npos) return false;
    const std::string name = in.substr(i + 1, semi - i - 1);
    static const std::map<std::string, char> kEntities = {
        {"amp", '&'}, {"lt", '<'}, {"gt", '>'}, {"quot", '"'}, {"apos", '\''}};
    auto it = kEntities.find(name);
    if (it != kEntities.end()) {
      *out += it->second;
    } else if (name.size() > 1 && name[0] == '#' &&
               std::isdigit(static_cast<unsigned char>(name[1]))) {
      *out += static_cast<char>(std::stoi(name.substr(1)));
    } else {
      return false;
    }
    i = semi;
  }
  return true;
}

inline XmlDoc ParseXml(const std::string& s) {
  XmlDoc doc;
  auto fail = [&](const std::string& why, size_t at) {
    doc.ok = false;
    doc.error = why + " at offset " + std::to_string(at);
    return doc;
  };
  size_t i = 0;
  if (s.compare(0, 5, "<?xml") == 0) {
    i = s.find("?>");
    if (i == std::string::npos) return fail("unterminated prolog", 0);
    i += 2;
  }
  std::vector<size_t> stack;  // indices of open elements
  int roots = 0;
  while (i < s.size()) {
    if (s[i] != '<') {
      const size_t next = s.find('<', i);
      const std::string raw = s.substr(i, next == std::string::npos ? std::string::npos : next - i);
      std::string text;
      if (!Unescape(raw, &text)) return fail("bad text", i);
      const bool blank = text.find_first_not_of(" \t\r\n") == std::string::npos;
      if (!blank && stack.empty()) return fail("text outside the root", i);
      if (!stack.empty()) doc.elements[stack.back()].text += text;
      if (next == std::string::npos) break;
      i = next;
      continue;
    }
    const size_t close = s.find('>', i);
    if (close == std::string::npos) return fail("unterminated tag", i);
    std::string body = s.substr(i + 1, close - i - 1);
    if (!body.empty() && body[0] == '/') {  // end tag
      const std::string name = body.substr(1);
      if (stack.empty() || doc.elements[stack.back()].tag != name)
        return fail("unbalanced </" + name + ">", i);
      stack.pop_back();
      i = close + 1;
      continue;
    }
    const bool empty = !body.empty() && body.back() == '/';
    if (empty) body.pop_back();
    XmlElement e;
    size_t j = 0;
    while (j < body.size() && !std::isspace(static_cast<unsigned char>(body[j]))) ++j;
    e.tag = body.substr(0, j);
    if (e.tag.empty() || !std::isalpha(static_cast<unsigned char>(e.tag[0])))
      return fail("bad tag name", i);
    for (;;) {
      while (j < body.size() && std::isspace(static_cast<unsigned char>(body[j]))) ++j;
      if (j >= body.size()) break;
      const size_t eq = body.find('=', j);
      if (eq == std::string::npos || eq + 1 >= body.size() || body[eq + 1] != '"')
        return fail("attribute without a quoted value", i);
      const std::string name = body.substr(j, eq - j);
      const size_t end = body.find('"', eq + 2);
      if (end == std::string::npos) return fail("unterminated attribute", i);
      std::string value;
      if (!Unescape(body.substr(eq + 2, end - eq - 2), &value)) return fail("bad attribute", i);
      if (!e.attrs.emplace(name, value).second) return fail("duplicate attribute " + name, i);
      j = end + 1;
    }
    if (stack.empty() && ++roots > 1) return fail("second root", i);
    e.depth = static_cast<int>(stack.size());
    doc.elements.push_back(e);
    if (!empty) stack.push_back(doc.elements.size() - 1);
    i = close + 1;
  }
  if (!stack.empty()) return fail("unclosed <" + doc.elements[stack.back()].tag + ">", s.size());
  if (roots != 1) return fail("no root", 0);
  doc.ok = true;
  return doc;
}

}  // namespace figures_test
