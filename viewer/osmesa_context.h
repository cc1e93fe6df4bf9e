// An OSMesa OpenGL 3.3 core context. Kept apart from gl_api.h: osmesa.h pulls in the legacy GL/gl.h, which
// hides glcorearb.h's function pointer types for the GL 1.x entry points.
#pragma once

#include <cstdint>
#include <vector>

namespace q3view {

class OsMesaContext {
  public:
    // Throws std::runtime_error when OSMesa cannot create a 3.3 core context of this size.
    OsMesaContext(int width, int height);
    ~OsMesaContext();
    OsMesaContext(const OsMesaContext&) = delete;
    OsMesaContext& operator=(const OsMesaContext&) = delete;

    void makeCurrent(); // throws std::runtime_error

    using Proc = void (*)();
    static Proc procAddress(const char* name); // OSMesaGetProcAddress

  private:
    void* context_ = nullptr;     // OSMesaContext
    std::vector<uint8_t> buffer_; // OSMesa's colour buffer; drawing goes to a framebuffer object
    int width_, height_;
};

} // namespace q3view
