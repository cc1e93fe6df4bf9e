#include "osmesa_context.h"

#include <GL/osmesa.h>

#include <stdexcept>
#include <string>

namespace q3view {

OsMesaContext::OsMesaContext(int width, int height) : width_(width), height_(height) {
    const int attributes[] = {OSMESA_FORMAT,
                              OSMESA_RGBA,
                              OSMESA_DEPTH_BITS,
                              24,
                              OSMESA_PROFILE,
                              OSMESA_CORE_PROFILE,
                              OSMESA_CONTEXT_MAJOR_VERSION,
                              3,
                              OSMESA_CONTEXT_MINOR_VERSION,
                              3,
                              0};
    context_ = OSMesaCreateContextAttribs(attributes, nullptr);
    if (context_ == nullptr) throw std::runtime_error("OSMesa cannot create an OpenGL 3.3 core context");
    buffer_.resize(size_t(width) * size_t(height) * 4);
}

OsMesaContext::~OsMesaContext() {
    OSMesaDestroyContext(static_cast<OSMesaContext>(context_));
}

void OsMesaContext::makeCurrent() {
    if (!OSMesaMakeCurrent(static_cast<OSMesaContext>(context_), buffer_.data(), GL_UNSIGNED_BYTE, width_,
                           height_))
        throw std::runtime_error("OSMesaMakeCurrent failed for " + std::to_string(width_) + "x" +
                                 std::to_string(height_));
}

OsMesaContext::Proc OsMesaContext::procAddress(const char* name) {
    return OSMesaGetProcAddress(name);
}

} // namespace q3view
