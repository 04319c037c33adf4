// Sunlit's libfreenect2 stand-in: the packet pipelines (CPU only; see config.h).
#ifndef SUNLIT_STANDIN_LIBFREENECT2_PACKET_PIPELINE_H
#define SUNLIT_STANDIN_LIBFREENECT2_PACKET_PIPELINE_H
#include <libfreenect2/config.h>

namespace libfreenect2 {

class LIBFREENECT2_API PacketPipeline {
 public:
  PacketPipeline();
  virtual ~PacketPipeline();
};

class LIBFREENECT2_API CpuPacketPipeline : public PacketPipeline {
 public:
  CpuPacketPipeline();
  virtual ~CpuPacketPipeline();
};

}  // namespace libfreenect2
#endif
