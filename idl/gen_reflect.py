#!/usr/bin/env python3
"""Generates field-level reflection for the ecoflight DDS types from ecoflight.idl.

Output (into the build tree, next to fastddsgen's code, never committed):
  ecoflight_reflect.h / ecoflight_reflect.cpp, namespace ecoflight::reflect:
    - to_json(out, sample): one JSON object, field names as in the IDL, enums by name, arrays and
      sequences as arrays, nested structs as objects, non-finite doubles as null;
    - csv_header(out) / csv_row(out, sample): one column per scalar (arrays flattened as name[i],
      nested structs as outer.inner; a sequence is one cell holding its JSON array);
    - json_schema(): a JSON Schema (draft 2020-12) of that JSON, for Foxglove's JSON encoding;
    - types() / find_type(name): every struct by its DDS type name ("ecoflight::PlantState") with
      a factory for fastddsgen's PubSubType, so a tool can read any topic from the type name that
      discovery announces.

The IDL subset parsed is the one ecoflight.idl uses (docs/topics.md): one module; typedefs of
fixed-size arrays; enums; structs whose members are basic types, string / string<N>, enums,
typedef'd or inline fixed arrays, sequence<T> and sequence<T, N>, and other structs; @key annotations.
"""
import re
import sys

BASIC = {
    "unsigned long long": ("std::uint64_t", "integer"),
    "long long": ("std::int64_t", "integer"),
    "unsigned long": ("std::uint32_t", "integer"),
    "long": ("std::int32_t", "integer"),
    "unsigned short": ("std::uint16_t", "integer"),
    "short": ("std::int16_t", "integer"),
    "octet": ("std::uint8_t", "integer"),
    "double": ("double", "number"),
    "float": ("float", "number"),
    "boolean": ("bool", "boolean"),
}


class Type:
    """kind: basic | string | enum | struct | array | sequence."""

    def __init__(self, kind, name=None, elem=None, size=None):
        self.kind, self.name, self.elem, self.size = kind, name, elem, size


def parse(text):
    text = re.sub(r"//[^\n]*", "", text)
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    m = re.search(r"module\s+(\w+)\s*\{(.*)\}\s*;", text, flags=re.S)
    if not m:
        sys.exit("gen_reflect: no module in the IDL")
    module, body = m.group(1), m.group(2)
    typedefs, enums, structs = {}, {}, []
    pos = 0
    token = re.compile(r"\s*(typedef|enum|struct)\s+", re.S)
    while True:
        t = token.match(body, pos)
        if not t:
            if body[pos:].strip():
                sys.exit("gen_reflect: cannot parse IDL near: " + body[pos:pos + 80].strip())
            break
        kw, pos = t.group(1), t.end()
        if kw == "typedef":
            end = body.index(";", pos)
            decl = " ".join(body[pos:end].split())
            dm = re.fullmatch(r"(.+?)\s+(\w+)\s*\[\s*(\d+)\s*\]", decl)
            if not dm:
                sys.exit("gen_reflect: unsupported typedef: " + decl)
            typedefs[dm.group(2)] = Type("array", elem=resolve(dm.group(1), typedefs, enums, structs), size=int(dm.group(3)))
            pos = end + 1
        else:
            nm = re.match(r"(\w+)\s*\{", body[pos:])
            name = nm.group(1)
            start = pos + nm.end()
            end = body.index("}", start)
            inner = body[start:end]
            pos = body.index(";", end) + 1
            if kw == "enum":
                enums[name] = [e.strip() for e in inner.split(",") if e.strip()]
            else:
                members = []
                for decl in inner.split(";"):
                    decl = " ".join(decl.split())
                    if not decl:
                        continue
                    key = "@key" in decl
                    decl = decl.replace("@key", "").strip()
                    mm = re.fullmatch(r"(.+?)\s+(\w+)\s*(?:\[\s*(\d+)\s*\])?", decl)
                    if not mm:
                        sys.exit("gen_reflect: unsupported member in %s: %s" % (name, decl))
                    ty = resolve(mm.group(1), typedefs, enums, structs)
                    if mm.group(3):
                        ty = Type("array", elem=ty, size=int(mm.group(3)))
                    members.append((mm.group(2), ty, key))
                structs.append((name, members))
    return module, enums, structs


def resolve(spec, typedefs, enums, structs):
    spec = " ".join(spec.split())
    if spec in BASIC:
        return Type("basic", name=spec)
    sm = re.fullmatch(r"string(?:\s*<\s*(\d+)\s*>)?", spec)
    if sm:
        return Type("string", size=int(sm.group(1)) if sm.group(1) else None)
    qm = re.fullmatch(r"sequence\s*<\s*(.+?)\s*(?:,\s*(\d+)\s*)?>", spec)
    if qm:
        return Type("sequence", elem=resolve(qm.group(1), typedefs, enums, structs),
                    size=int(qm.group(2)) if qm.group(2) else None)
    if spec in typedefs:
        return typedefs[spec]
    if spec in enums:
        return Type("enum", name=spec)
    if spec in [s for s, _ in structs]:
        return Type("struct", name=spec)
    sys.exit("gen_reflect: unknown type '%s'" % spec)


def json_expr(ty, expr, module, indent, out="out"):
    """C++ statements that append the JSON of `expr` (of type ty) to the string `out`."""
    pad = " " * indent
    if ty.kind == "basic":
        fn = {"double": "put_double", "float": "put_double", "boolean": "put_bool"}.get(ty.name, "put_int")
        return [pad + "%s(%s, %s);" % (fn, out, expr)]
    if ty.kind == "string":
        return [pad + "put_string(%s, str_of(%s));" % (out, expr)]
    if ty.kind == "enum":
        return [pad + "put_string(%s, enum_name(%s));" % (out, expr)]
    if ty.kind == "struct":
        return [pad + "to_json(%s, %s);" % (out, expr)]
    var = "e%d" % indent
    lines = [pad + "%s += '[';" % out, pad + "{", pad + "  bool first%d = true;" % indent,
             pad + "  for (const auto& %s : %s) {" % (var, expr),
             pad + "    if (!first%d) %s += ',';" % (indent, out), pad + "    first%d = false;" % indent]
    lines += json_expr(ty.elem, var, module, indent + 4, out)
    lines += [pad + "  }", pad + "}", pad + "%s += ']';" % out]
    return lines


def csv_columns(ty, name):
    """(column name, accessor suffix, type) for each CSV column of a member."""
    if ty.kind == "array":
        cols = []
        for i in range(ty.size):
            for cn, acc, t in csv_columns(ty.elem, ""):
                cols.append(("%s[%d]%s" % (name, i, cn), "[%d]%s" % (i, acc), t))
        return cols
    if ty.kind == "struct":
        cols = []
        for mname, mty, _ in STRUCTS[ty.name]:
            for cn, acc, t in csv_columns(mty, mname):
                cols.append(("%s.%s" % (name, cn) if name else cn, ".%s()%s" % (mname, acc), t))
        return cols
    return [(name, "", ty)]


def schema_of(ty, enums):
    if ty.kind == "basic":
        return '{"type":"%s"}' % BASIC[ty.name][1]
    if ty.kind == "string":
        return '{"type":"string"%s}' % (',"maxLength":%d' % ty.size if ty.size else "")
    if ty.kind == "enum":
        return '{"type":"string","enum":[%s]}' % ",".join('"%s"' % e for e in enums[ty.name])
    if ty.kind == "struct":
        return struct_schema(ty.name, enums)
    items = schema_of(ty.elem, enums)
    if ty.kind == "array":
        return '{"type":"array","items":%s,"minItems":%d,"maxItems":%d}' % (items, ty.size, ty.size)
    if ty.size:  # a bounded sequence
        return '{"type":"array","items":%s,"maxItems":%d}' % (items, ty.size)
    return '{"type":"array","items":%s}' % items


def struct_schema(name, enums):
    props = ",".join('"%s":%s' % (m, schema_of(t, enums)) for m, t, _ in STRUCTS[name])
    req = ",".join('"%s"' % m for m, _, _ in STRUCTS[name])
    return '{"type":"object","title":"ecoflight::%s","properties":{%s},"required":[%s]}' % (name, props, req)


def cxx_string(s):
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


STRUCTS = {}


def main():
    if len(sys.argv) != 4:
        sys.exit("usage: gen_reflect.py ecoflight.idl OUT.h OUT.cpp")
    module, enums, structs = parse(open(sys.argv[1]).read())
    STRUCTS.update({n: m for n, m in structs})
    header = [
        "// Generated by idl/gen_reflect.py from ecoflight.idl: do not edit.",
        "#pragma once", "", "#include <cstdint>", "#include <string>", "#include <string_view>", "#include <vector>", "",
        "#include <fastdds/dds/topic/TopicDataType.hpp>", "", "#include <ecoflight.h>", "",
        "namespace %s::reflect {" % module, ""]
    for e in enums:
        header.append("const char* enum_name(%s::%s v);" % (module, e))
    header.append("")
    for n, _ in structs:
        header += ["void to_json(std::string& out, const %s::%s& v);" % (module, n),
                   "void csv_row(std::string& out, const %s::%s& v);" % (module, n)]
    header += [
        "",
        "/// One struct of the IDL, by its DDS type name.",
        "struct TypeInfo {",
        "  const char* type_name;    // \"%s::PlantState\"" % module,
        "  const char* json_schema;  // JSON Schema of to_json's output",
        "  const char* csv_header;   // CSV column names, comma-separated",
        "  bool has_vehicle_id;      // a vehicle_id member (every topic type has one)",
        "  eprosima::fastdds::dds::TopicDataType* (*make_pubsub)();  // new fastddsgen PubSubType",
        "  void* (*create)();",
        "  void (*destroy)(void*);",
        "  void (*to_json)(std::string& out, const void* sample);",
        "  void (*csv_row)(std::string& out, const void* sample);",
        "  std::uint32_t (*vehicle_id)(const void* sample);  // 0 without has_vehicle_id",
        "};",
        "const std::vector<TypeInfo>& types();",
        "/// nullptr when the name is not an ecoflight type.",
        "const TypeInfo* find_type(std::string_view type_name);",
        "", "}  // namespace %s::reflect" % module]
    src = [
        "// Generated by idl/gen_reflect.py from ecoflight.idl: do not edit.",
        '#include "ecoflight_reflect.h"', "", "#include <ecoflightPubSubTypes.h>", "", "#include <cmath>", "#include <iterator>", "#include <mutex>",
        "#include <fmt/format.h>", "", "namespace %s::reflect {" % module, "namespace {", "",
        "void put_double(std::string& out, double v) {",
        "  if (!std::isfinite(v)) { out += \"null\"; return; }",
        "  fmt::format_to(std::back_inserter(out), \"{}\", v);",
        "}",
        "template <class I> void put_int(std::string& out, I v) { fmt::format_to(std::back_inserter(out), \"{}\", v); }",
        "void put_bool(std::string& out, bool v) { out += v ? \"true\" : \"false\"; }",
        "void put_string(std::string& out, std::string_view s) {",
        "  out += '\"';",
        "  for (const char c : s) {",
        "    switch (c) {",
        "      case '\"': out += \"\\\\\\\"\"; break;",
        "      case '\\\\': out += \"\\\\\\\\\"; break;",
        "      case '\\n': out += \"\\\\n\"; break;",
        "      case '\\r': out += \"\\\\r\"; break;",
        "      case '\\t': out += \"\\\\t\"; break;",
        "      default:",
        "        if (static_cast<unsigned char>(c) < 0x20) fmt::format_to(std::back_inserter(out), \"\\\\u{:04x}\", static_cast<int>(c));",
        "        else out += c;",
        "    }",
        "  }",
        "  out += '\"';",
        "}",
        "std::string_view str_of(const std::string& s) { return s; }",
        "template <size_t N> std::string_view str_of(const eprosima::fastrtps::fixed_string<N>& s) { return std::string_view(s.c_str(), s.size()); }",
        "/// A CSV cell: plain for numbers, quoted (quotes doubled) for text.",
        "void csv_text(std::string& out, std::string_view s) {",
        "  out += '\"';",
        "  for (const char c : s) { if (c == '\"') out += '\"'; out += c; }",
        "  out += '\"';",
        "}",
        "void csv_double(std::string& out, double v) {",
        "  if (std::isnan(v)) { out += \"nan\"; return; }",
        "  fmt::format_to(std::back_inserter(out), \"{}\", v);",
        "}",
        "/// fastddsgen's getKey() uses buffers of the type support: one call at a time (the same",
        "/// guard as ecoflight::dds::KeySafeType, which this library does not depend on).",
        "template <class PST>",
        "class KeySafe : public PST {",
        " public:",
        "  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle, bool force_md5 = false) override {",
        "    std::lock_guard lock(m_);",
        "    return PST::getKey(data, handle, force_md5);",
        "  }",
        " private:",
        "  std::mutex m_;",
        "};",
        "", "}  // namespace", ""]
    for e, values in enums.items():
        src += ["const char* enum_name(%s::%s v) {" % (module, e), "  switch (v) {"]
        src += ["    case %s::%s: return \"%s\";" % (module, x, x) for x in values]
        src += ["  }", "  return \"?\";", "}", ""]
    for n, members in structs:
        src += ["void to_json(std::string& out, const %s::%s& v) {" % (module, n), "  out += '{';"]
        for i, (m, ty, _) in enumerate(members):
            src.append("  out += \"%s\\\"%s\\\":\";" % ("," if i else "", m))
            src += json_expr(ty, "v.%s()" % m, module, 2)
        src += ["  out += '}';", "}", ""]
        src += ["void csv_row(std::string& out, const %s::%s& v) {" % (module, n)]
        first = True
        for m, ty, _ in members:
            for cn, acc, t in csv_columns(ty, m):
                if not first:
                    src.append("  out += ',';")
                first = False
                e = "v.%s()%s" % (m, acc)
                if t.kind == "basic":
                    fn = {"double": "csv_double", "float": "csv_double", "boolean": "put_bool"}.get(t.name, "put_int")
                    src.append("  %s(out, %s);" % (fn, e))
                elif t.kind == "string":
                    src.append("  csv_text(out, str_of(%s));" % e)
                elif t.kind == "enum":
                    src.append("  out += enum_name(%s);" % e)
                else:  # a sequence: its JSON in one quoted cell
                    src += ["  {", "    std::string j;"] + json_expr(t, e, module, 4, "j")
                    src += ["    csv_text(out, j);", "  }"]
        src += ["}", ""]
    src += ["const std::vector<TypeInfo>& types() {", "  static const std::vector<TypeInfo> all{"]
    for n, members in structs:
        cols = ",".join(cn for m, ty, _ in members for cn, _, _ in csv_columns(ty, m))
        has_vid = any(m == "vehicle_id" for m, _, _ in members)
        q = "%s::%s" % (module, n)
        src += [
            "      TypeInfo{%s, %s, %s, %s," % (cxx_string(q), cxx_string(struct_schema(n, enums)), cxx_string(cols),
                                             "true" if has_vid else "false"),
            "               []() -> eprosima::fastdds::dds::TopicDataType* { return new KeySafe<%sPubSubType>(); }," % q,
            "               []() -> void* { return new %s(); }," % q,
            "               [](void* p) { delete static_cast<%s*>(p); }," % q,
            "               [](std::string& out, const void* p) { to_json(out, *static_cast<const %s*>(p)); }," % q,
            "               [](std::string& out, const void* p) { csv_row(out, *static_cast<const %s*>(p)); }," % q,
            "               [](const void* p) -> std::uint32_t { return %s; }}," %
            ("static_cast<const %s*>(p)->vehicle_id()" % q if has_vid else "(void)p, 0u")]
    src += ["  };", "  return all;", "}", "",
            "const TypeInfo* find_type(std::string_view type_name) {",
            "  for (const auto& t : types())",
            "    if (type_name == t.type_name) return &t;",
            "  return nullptr;", "}", "", "}  // namespace %s::reflect" % module]
    open(sys.argv[2], "w").write("\n".join(header) + "\n")
    open(sys.argv[3], "w").write("\n".join(src) + "\n")


if __name__ == "__main__":
    main()
