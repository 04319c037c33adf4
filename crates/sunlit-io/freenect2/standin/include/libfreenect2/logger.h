// Sunlit's libfreenect2 stand-in: the logging interface of libfreenect2's logger.h.
#ifndef LIBFREENECT2_LOGGER_H_
#define LIBFREENECT2_LOGGER_H_
#include <libfreenect2/config.h>
#include <string>

namespace libfreenect2 {

class LIBFREENECT2_API Logger {
 public:
  enum Level { None = 0, Error = 1, Warning = 2, Info = 3, Debug = 4 };
  // Info, or LIBFREENECT2_LOGGER_LEVEL (a level's name, any case)
  static Level getDefaultLevel();
  static std::string level2str(Level level);
  virtual ~Logger();
  virtual Level level() const;
  virtual void log(Level level, const std::string &message) = 0;

 protected:
  Level level_;
};

LIBFREENECT2_API Logger *createConsoleLogger(Logger::Level level);
LIBFREENECT2_API Logger *createConsoleLoggerWithDefaultLevel();
LIBFREENECT2_API Logger *getGlobalLogger();
// The library owns (and frees) the logger; NULL disables logging.
LIBFREENECT2_API void setGlobalLogger(Logger *logger);

}  // namespace libfreenect2
#endif
