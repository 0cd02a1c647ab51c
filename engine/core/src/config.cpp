#include "sonopilot/core/config.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "sonopilot/core/errors.hpp"

namespace sonopilot {

ConfigError::ConfigError(std::string key, std::string value, std::string allowed, std::string origin)
    : std::runtime_error("config: " + key + " = " + value + " (from " + origin + "): " + allowed),
      key_(std::move(key)),
      value_(std::move(value)),
      allowed_(std::move(allowed)),
      origin_(std::move(origin)) {}

ConfigParseError::ConfigParseError(std::string file, int line, int column, const std::string& reason)
    : std::runtime_error(file + ":" + std::to_string(line) + ":" + std::to_string(column) +
                         ": malformed JSON: " + reason),
      file_(std::move(file)),
      line_(line),
      column_(column) {}

namespace config {
namespace {

std::vector<std::string_view> splitKey(std::string_view key) {
    std::vector<std::string_view> parts;
    std::size_t start = 0;
    while (true) {
        const auto dot = key.find('.', start);
        parts.push_back(
            key.substr(start, dot == std::string_view::npos ? std::string_view::npos : dot - start));
        if (dot == std::string_view::npos) {
            return parts;
        }
        start = dot + 1;
    }
}

nlohmann::json nest(std::string_view key, nlohmann::json value) {
    const auto parts = splitKey(key);
    for (auto it = parts.rbegin(); it != parts.rend(); ++it) {
        nlohmann::json wrapped = nlohmann::json::object();
        wrapped[std::string(*it)] = std::move(value);
        value = std::move(wrapped);
    }
    return value;
}

void deepMerge(nlohmann::json& target, const nlohmann::json& layer) {
    for (const auto& [name, value] : layer.items()) {
        if (value.is_object() && target.contains(name) && target[name].is_object()) {
            deepMerge(target[name], value);
        } else {
            target[name] = value;
        }
    }
}

std::string formatNumber(double v) {
    std::ostringstream out;
    out.precision(15);
    out << v;
    return out.str();
}

std::size_t editDistance(std::string_view a, std::string_view b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) {
        row[j] = j;
    }
    for (std::size_t i = 1; i <= a.size(); ++i) {
        std::size_t diagonal = row[0];
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const std::size_t above = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0U : 1U)});
            diagonal = above;
        }
    }
    return row[b.size()];
}

// Whether one leaf value has the spec's type and lies in its range or choices.
bool valueMatches(const KeySpec& spec, const nlohmann::json& v) {
    if (v.is_null()) {
        return spec.nullable;
    }
    switch (spec.type) {
        case ValueType::Bool:
            return v.is_boolean();
        case ValueType::Integer: {
            if (v.is_number_integer()) {
                const auto n = static_cast<double>(v.get<long long>());
                return n >= spec.min && n <= spec.max;
            }
            return false;
        }
        case ValueType::Number: {
            if (!v.is_number()) {
                return false;
            }
            const double n = v.get<double>();
            return std::isfinite(n) && n >= spec.min && n <= spec.max;
        }
        case ValueType::String:
            return v.is_string() && (!spec.accepts || spec.accepts(v.get<std::string>()));
        case ValueType::Choice:
            return v.is_string() && std::find(spec.choices.begin(), spec.choices.end(),
                                              v.get<std::string>()) != spec.choices.end();
    }
    return false;
}

}  // namespace

std::string KeySpec::allowedText() const {
    std::string text;
    switch (type) {
        case ValueType::Bool:
            text = "true or false";
            break;
        case ValueType::Integer:
            text = "an integer in [" + formatNumber(min) + ", " + formatNumber(max) + "]";
            break;
        case ValueType::Number:
            text = "a number in [" + formatNumber(min) + ", " + formatNumber(max) + "]";
            break;
        case ValueType::String:
            text = acceptsHelp.empty() ? "a string" : acceptsHelp;
            break;
        case ValueType::Choice: {
            text = "one of ";
            for (std::size_t i = 0; i < choices.size(); ++i) {
                text += (i == 0 ? "" : ", ") + choices[i];
            }
            break;
        }
    }
    return nullable ? text + ", or null" : text;
}

void Schema::add(KeySpec spec) {
    if (find(spec.key) != nullptr) {
        throw std::logic_error("config schema: duplicate key " + spec.key);
    }
    if (!valueMatches(spec, spec.defaultValue)) {
        throw std::logic_error("config schema: default of " + spec.key + " is not " + spec.allowedText());
    }
    keys_.push_back(std::move(spec));
}

const KeySpec* Schema::find(std::string_view key) const noexcept {
    const auto it = std::find_if(keys_.begin(), keys_.end(), [&](const KeySpec& s) { return s.key == key; });
    return it == keys_.end() ? nullptr : &*it;
}

bool Schema::isPrefix(std::string_view prefix) const noexcept {
    return std::any_of(keys_.begin(), keys_.end(), [&](const KeySpec& s) {
        return s.key.size() > prefix.size() && s.key.compare(0, prefix.size(), prefix) == 0 &&
               s.key[prefix.size()] == '.';
    });
}

std::string Schema::closestKey(std::string_view key) const {
    const KeySpec* best = nullptr;
    std::size_t bestDistance = 4;  // suggest only near misses
    for (const auto& spec : keys_) {
        const auto d = editDistance(key, spec.key);
        if (d < bestDistance) {
            bestDistance = d;
            best = &spec;
        }
    }
    return best == nullptr ? std::string() : best->key;
}

nlohmann::json Schema::defaults() const {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& spec : keys_) {
        deepMerge(out, nest(spec.key, spec.defaultValue));
    }
    return out;
}

void Schema::validate(const nlohmann::json& layer, const std::string& origin) const {
    if (!layer.is_object()) {
        throw ConfigError("(top level)", layer.dump(), "must be a JSON object", origin);
    }
    validateObject(layer, "", origin);
}

void Schema::validateObject(const nlohmann::json& object, const std::string& prefix,
                            const std::string& origin) const {
    for (const auto& [name, value] : object.items()) {
        const std::string key = prefix.empty() ? name : prefix + "." + name;
        if (const KeySpec* spec = find(key)) {
            if (!valueMatches(*spec, value)) {
                throw ConfigError(key, value.dump(), "must be " + spec->allowedText(), origin);
            }
        } else if (isPrefix(key)) {
            if (!value.is_object()) {
                throw ConfigError(key, value.dump(), "must be an object (a group of keys)", origin);
            }
            validateObject(value, key, origin);
        } else {
            const auto suggestion = closestKey(key);
            throw ConfigError(
                key, value.dump(),
                suggestion.empty() ? "unknown key" : "unknown key; did you mean " + suggestion + "?", origin);
        }
    }
}

std::optional<std::filesystem::path> userConfigPath() {
    if (const char* xdg = std::getenv("XDG_CONFIG_HOME"); xdg != nullptr && *xdg != '\0') {
        return std::filesystem::path(xdg) / "sonopilot" / "config.json";
    }
    if (const char* home = std::getenv("HOME"); home != nullptr && *home != '\0') {
        return std::filesystem::path(home) / ".config" / "sonopilot" / "config.json";
    }
    return std::nullopt;
}

nlohmann::json parseJson(std::string_view text, const std::string& origin) {
    try {
        return nlohmann::json::parse(text);
    } catch (const nlohmann::json::parse_error& e) {
        // e.byte is the 1-based offset of the character that broke the parse.
        const std::size_t offset = e.byte == 0 ? 0 : std::min<std::size_t>(e.byte - 1, text.size());
        int line = 1;
        int column = 1;
        for (std::size_t i = 0; i < offset; ++i) {
            if (text[i] == '\n') {
                ++line;
                column = 1;
            } else {
                ++column;
            }
        }
        std::string reason = e.what();
        if (const auto pos = reason.find(": "); pos != std::string::npos) {
            reason =
                reason.substr(pos + 2);  // drop nlohmann's "[json.exception...] parse error at ..." prefix
        }
        throw ConfigParseError(origin, line, column, reason);
    }
}

nlohmann::json readJsonFile(const std::filesystem::path& path, const std::string& key) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        throw ConfigError(key, path.string(), "cannot open the file for reading", "command line");
    }
    std::ostringstream text;
    text << in.rdbuf();
    return parseJson(text.str(), path.string());
}

Config::Config(const Schema& schema) : schema_(&schema), effective_(schema.defaults()) {}

Config Config::load(const Sources& sources, const Schema& schema) {
    Config config(schema);
    if (sources.userFile && std::filesystem::exists(*sources.userFile)) {
        config.merge(readJsonFile(*sources.userFile, "user config"), sources.userFile->string());
    }
    if (sources.configFile) {
        config.merge(readJsonFile(*sources.configFile, "--config"), sources.configFile->string());
    }
    for (const auto& assignment : sources.sets) {
        config.set(assignment);
    }
    return config;
}

void Config::merge(const nlohmann::json& layer, const std::string& origin) {
    schema_->validate(layer, origin);
    deepMerge(effective_, layer);
}

void Config::set(std::string_view assignment) {
    const auto eq = assignment.find('=');
    if (eq == std::string_view::npos || eq == 0) {
        throw ConfigError(std::string(assignment), "", "--set takes key=value", "--set");
    }
    const auto key = assignment.substr(0, eq);
    const auto text = assignment.substr(eq + 1);
    const KeySpec* spec = schema_->find(key);
    nlohmann::json value = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
    const bool stringKey =
        spec != nullptr && (spec->type == ValueType::String || spec->type == ValueType::Choice);
    if (value.is_discarded() || (stringKey && !value.is_string() && !(spec->nullable && value.is_null()))) {
        value = std::string(text);  // plain words are strings: --set log.level=debug
    }
    merge(nest(key, std::move(value)), "--set");
}

const nlohmann::json& Config::at(std::string_view key, ValueType expected) const {
    const KeySpec* spec = schema_->find(key);
    if (spec == nullptr || spec->type != expected) {
        throw std::logic_error("config: no key " + std::string(key) + " of the requested type in the schema");
    }
    const nlohmann::json* node = &effective_;
    for (const auto part : splitKey(key)) {
        node = &node->at(std::string(part));
    }
    return *node;
}

bool Config::getBool(std::string_view key) const {
    return at(key, ValueType::Bool).get<bool>();
}
long long Config::getInt(std::string_view key) const {
    return at(key, ValueType::Integer).get<long long>();
}
double Config::getNumber(std::string_view key) const {
    return at(key, ValueType::Number).get<double>();
}

std::optional<double> Config::getOptionalNumber(std::string_view key) const {
    const auto& v = at(key, ValueType::Number);
    return v.is_null() ? std::nullopt : std::optional<double>(v.get<double>());
}

std::string Config::getString(std::string_view key) const {
    const KeySpec* spec = schema_->find(key);
    const auto& v =
        at(key, spec != nullptr && spec->type == ValueType::Choice ? ValueType::Choice : ValueType::String);
    return v.get<std::string>();
}

}  // namespace config
}  // namespace sonopilot
