// Sunlit's libfreenect2 stand-in: one LED's state, as libfreenect2's LedSettings.
#ifndef LED_SETTINGS_H_
#define LED_SETTINGS_H_
#include <stdint.h>

namespace libfreenect2 {

struct LedSettings {
  uint16_t LedId;         // 0 or 1
  uint16_t Mode;          // 0 constant, 1 blinking between the levels every IntervalInMs
  uint16_t StartLevel;    // 0..1000
  uint16_t StopLevel;     // 0..1000
  uint32_t IntervalInMs;
  uint32_t Reserved;
};

}  // namespace libfreenect2
#endif
