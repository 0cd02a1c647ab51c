#pragma once
// One JSON configuration, layered: built-in defaults, then the user file
// ($XDG_CONFIG_HOME/sonopilot/config.json), then --config FILE, then --set key=value. Every layer is
// validated against the schema before it is merged: unknown keys, wrong types and out-of-range values are
// rejected with the key, the value and what is allowed. No default is ever substituted for a rejected value.
// docs/configuration.md documents every key.

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace sonopilot::config {

enum class ValueType { Bool, Integer, Number, String, Choice };

struct KeySpec {
    std::string key;  ///< dotted path, units in the last component where they could be misread (`cycle_ms`)
    ValueType type = ValueType::String;
    nlohmann::json defaultValue;
    double min = 0.0;  ///< inclusive bounds for Integer and Number
    double max = 0.0;
    std::vector<std::string> choices;               ///< for Choice
    bool nullable = false;                          ///< null is a valid value (meaning "not set")
    std::function<bool(std::string_view)> accepts;  ///< for String: an extra check of the value, if set
    std::string acceptsHelp;                        ///< what the check allows, for the error message
    std::string description;

    /// Human text for what is allowed: "integer in [1, 100]", "one of a, b", "string".
    [[nodiscard]] std::string allowedText() const;
};

class Schema {
public:
    void add(KeySpec spec);
    [[nodiscard]] const KeySpec* find(std::string_view key) const noexcept;
    [[nodiscard]] const std::vector<KeySpec>& keys() const noexcept { return keys_; }
    /// The defaults as one nested JSON object.
    [[nodiscard]] nlohmann::json defaults() const;
    /// Throws ConfigError for the first unknown key, wrong type or out-of-range value in `layer`.
    void validate(const nlohmann::json& layer, const std::string& origin) const;

    /// The schema of Sonopilot itself (config_schema.cpp).
    [[nodiscard]] static const Schema& builtin();

private:
    void validateObject(const nlohmann::json& object, const std::string& prefix,
                        const std::string& origin) const;
    [[nodiscard]] bool isPrefix(std::string_view prefix) const noexcept;
    [[nodiscard]] std::string closestKey(std::string_view key) const;
    std::vector<KeySpec> keys_;
};

/// Where the layers come from. Missing optional user file is skipped; a missing --config file is an error.
struct Sources {
    std::optional<std::filesystem::path> userFile;
    std::optional<std::filesystem::path> configFile;
    std::vector<std::string> sets;  ///< "key=value", value as JSON, or as a plain string for string keys
};

/// The user file's path: $XDG_CONFIG_HOME/sonopilot/config.json, else $HOME/.config/sonopilot/config.json.
[[nodiscard]] std::optional<std::filesystem::path> userConfigPath();

/// Parses JSON text; throws ConfigParseError with 1-based line and column on malformed input.
[[nodiscard]] nlohmann::json parseJson(std::string_view text, const std::string& origin);

/// Reads and parses a JSON file. An unreadable file throws ConfigError with `key` (the option that named it);
/// malformed JSON throws ConfigParseError naming the file.
[[nodiscard]] nlohmann::json readJsonFile(const std::filesystem::path& path, const std::string& key);

class Config {
public:
    /// Defaults only.
    explicit Config(const Schema& schema = Schema::builtin());
    /// Loads and validates every layer in order. Throws ConfigError or ConfigParseError.
    static Config load(const Sources& sources, const Schema& schema = Schema::builtin());

    /// Validates and merges one more layer on top.
    void merge(const nlohmann::json& layer, const std::string& origin);
    /// Applies one "key=value" override.
    void set(std::string_view assignment);

    [[nodiscard]] const nlohmann::json& effective() const noexcept { return effective_; }
    [[nodiscard]] bool getBool(std::string_view key) const;
    [[nodiscard]] long long getInt(std::string_view key) const;
    [[nodiscard]] double getNumber(std::string_view key) const;
    [[nodiscard]] std::optional<double> getOptionalNumber(std::string_view key) const;
    [[nodiscard]] std::string getString(std::string_view key) const;

private:
    [[nodiscard]] const nlohmann::json& at(std::string_view key, ValueType expected) const;
    const Schema* schema_;
    nlohmann::json effective_;
};

}  // namespace sonopilot::config
