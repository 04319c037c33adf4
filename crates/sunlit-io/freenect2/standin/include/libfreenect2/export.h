// Sunlit's libfreenect2 stand-in: the export macro libfreenect2's build generates (a static library here).
#ifndef LIBFREENECT2_EXPORT_H
#define LIBFREENECT2_EXPORT_H
#define LIBFREENECT2_EXPORT
#define LIBFREENECT2_NO_EXPORT
#endif
