// Sunlit's libfreenect2 stand-in: the packet pipelines of libfreenect2's packet_pipeline.h. config.h enables
// none of OpenGL, OpenCL or CUDA, so only the CPU (and dump) pipelines exist, as in such a build of the library.
#ifndef PACKET_PIPELINE_H_
#define PACKET_PIPELINE_H_
#include <libfreenect2/config.h>
#include <stdlib.h>

namespace libfreenect2 {

class DataCallback;
class RgbPacketProcessor;
class DepthPacketProcessor;
class PacketPipelineComponents;

class LIBFREENECT2_API PacketPipeline {
 public:
  typedef DataCallback PacketParser;
  PacketPipeline();
  virtual ~PacketPipeline();
  virtual PacketParser *getRgbPacketParser() const;
  virtual PacketParser *getIrPacketParser() const;
  virtual RgbPacketProcessor *getRgbPacketProcessor() const;
  virtual DepthPacketProcessor *getDepthPacketProcessor() const;

 protected:
  PacketPipelineComponents *comp_;
};

class LIBFREENECT2_API DumpPacketPipeline : public PacketPipeline {
 public:
  DumpPacketPipeline();
  virtual ~DumpPacketPipeline();
  const unsigned char *getDepthP0Tables(size_t *length);
  const float *getDepthXTable(size_t *length);
  const float *getDepthZTable(size_t *length);
  const short *getDepthLookupTable(size_t *length);
};

class LIBFREENECT2_API CpuPacketPipeline : public PacketPipeline {
 public:
  CpuPacketPipeline();
  virtual ~CpuPacketPipeline();
};

#ifdef LIBFREENECT2_WITH_OPENGL_SUPPORT
class LIBFREENECT2_API OpenGLPacketPipeline : public PacketPipeline {
 protected:
  void *parent_opengl_context_;
  bool debug_;

 public:
  OpenGLPacketPipeline(void *parent_opengl_context = 0, bool debug = false);
  virtual ~OpenGLPacketPipeline();
};
#endif

#ifdef LIBFREENECT2_WITH_OPENCL_SUPPORT
class LIBFREENECT2_API OpenCLPacketPipeline : public PacketPipeline {
 protected:
  const int deviceId;

 public:
  OpenCLPacketPipeline(const int deviceId = -1);
  virtual ~OpenCLPacketPipeline();
};
class LIBFREENECT2_API OpenCLKdePacketPipeline : public PacketPipeline {
 protected:
  const int deviceId;

 public:
  OpenCLKdePacketPipeline(const int deviceId = -1);
  virtual ~OpenCLKdePacketPipeline();
};
#endif

#ifdef LIBFREENECT2_WITH_CUDA_SUPPORT
class LIBFREENECT2_API CudaPacketPipeline : public PacketPipeline {
 protected:
  const int deviceId;

 public:
  CudaPacketPipeline(const int deviceId = -1);
  virtual ~CudaPacketPipeline();
};
class LIBFREENECT2_API CudaKdePacketPipeline : public PacketPipeline {
 protected:
  const int deviceId;

 public:
  CudaKdePacketPipeline(const int deviceId = -1);
  virtual ~CudaKdePacketPipeline();
};
#endif

}  // namespace libfreenect2
#endif
