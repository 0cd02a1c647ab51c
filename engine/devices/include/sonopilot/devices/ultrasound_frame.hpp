#pragma once
// One B-mode frame as a source delivers it, and the result of asking a source for the next one.

#include <cstdint>
#include <string>

#include <opencv2/core/mat.hpp>

namespace sonopilot::devices {

struct UltrasoundFrame {
    cv::Mat grey;             ///< CV_8UC1, the whole capture as the frame grabber delivers it
    std::uint64_t index = 0;  ///< position in the stream, counting from 0 and across loops
    double tS = 0.0;          ///< the source's time stamp of the frame, s
    std::string origin;       ///< where it came from (a file path, a simulated subject)
};

enum class ReadStatus { Ok, EndOfStream, Corrupt };

struct ReadResult {
    ReadStatus status = ReadStatus::EndOfStream;
    UltrasoundFrame frame;
    std::string error;  ///< for Corrupt: which frame and why
};

}  // namespace sonopilot::devices
