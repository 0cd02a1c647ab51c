#include "sonopilot/core/parse.hpp"

#include <charconv>
#include <cmath>

namespace sonopilot {

std::optional<std::array<double, 6>> parseSixNumbers(std::string_view text) {
    std::array<double, 6> values{};
    const char* p = text.data();
    const char* end = text.data() + text.size();
    const auto skipBlanks = [&] {
        while (p != end && (*p == ' ' || *p == '\t')) {
            ++p;
        }
    };
    for (std::size_t i = 0; i < values.size(); ++i) {
        skipBlanks();
        if (i > 0) {
            if (p == end || *p != ',') {
                return std::nullopt;
            }
            ++p;
            skipBlanks();
        }
        if (p != end && *p == '+') {
            ++p;  // from_chars takes no leading plus
            if (p != end && *p == '-') {
                return std::nullopt;
            }
        }
        const auto [next, error] = std::from_chars(p, end, values[i]);
        if (error != std::errc() || !std::isfinite(values[i])) {
            return std::nullopt;
        }
        p = next;
    }
    skipBlanks();
    if (p != end) {
        return std::nullopt;
    }
    return values;
}

}  // namespace sonopilot
