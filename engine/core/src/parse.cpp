#include "sonopilot/core/parse.hpp"

#include <charconv>
#include <cmath>

namespace sonopilot {

bool parseNumbers(std::string_view text, std::span<double> values) {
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
                return false;
            }
            ++p;
            skipBlanks();
        }
        if (p != end && *p == '+') {
            ++p;  // from_chars takes no leading plus
            if (p != end && *p == '-') {
                return false;
            }
        }
        const auto [next, error] = std::from_chars(p, end, values[i]);
        if (error != std::errc() || !std::isfinite(values[i])) {
            return false;
        }
        p = next;
    }
    skipBlanks();
    return p == end;
}

}  // namespace sonopilot
