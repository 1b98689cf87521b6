/**
 * @file line_log.cpp
 * @brief JSON event lines on a never-waiting byte stream.
 */
#include "firmware/engine/line_log.hpp"

namespace plc {

bool LineLog::flush() {
  return line_.flush(
      [this](const char* text, std::size_t size) -> long { return out_.try_write(text, size); });
}

bool LineLog::emit(const EngineEvent& e) {
  if (!flush()) {
    return false;
  }
  if (line_.take(e, channel_)) {
    (void)flush();  // what is left goes out at the next emit or flush
  }
  return true;
}

}  // namespace plc
