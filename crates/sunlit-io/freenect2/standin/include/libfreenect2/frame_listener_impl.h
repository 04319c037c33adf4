// Sunlit's libfreenect2 stand-in: SyncMultiFrameListener as libfreenect2's frame_listener_impl.h declares it.
#ifndef FRAME_LISTENER_IMPL_H_
#define FRAME_LISTENER_IMPL_H_
#include <libfreenect2/config.h>
#include <libfreenect2/frame_listener.hpp>
#include <map>

namespace libfreenect2 {

typedef std::map<Frame::Type, Frame *> FrameMap;

class SyncMultiFrameListenerImpl;

class LIBFREENECT2_API SyncMultiFrameListener : public FrameListener {
 public:
  // frame_types: a bitwise or of Frame::Type
  SyncMultiFrameListener(unsigned int frame_types);
  virtual ~SyncMultiFrameListener();
  bool hasNewFrame() const;
  // false when no complete set arrived within `milliseconds`
  bool waitForNewFrame(FrameMap &frame, int milliseconds);
  void waitForNewFrame(FrameMap &frame);
  void release(FrameMap &frame);
  virtual bool onNewFrame(Frame::Type type, Frame *frame);

 private:
  SyncMultiFrameListenerImpl *impl_;
};

}  // namespace libfreenect2
#endif
