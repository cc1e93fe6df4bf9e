#include "gl_api.h"

#include <cstdio>
#include <stdexcept>

namespace q3view {

GlApi GlApi::load(GetGlProcAddress getProcAddress) {
    GlApi gl;
#define Q3VIEW_GL_LOAD(Name, NAME)                                                                           \
    gl.Name = reinterpret_cast<PFNGL##NAME##PROC>(getProcAddress("gl" #Name));                               \
    if (gl.Name == nullptr) throw std::runtime_error("OpenGL function gl" #Name " is not available");
    Q3VIEW_GL_FUNCTIONS(Q3VIEW_GL_LOAD)
#undef Q3VIEW_GL_LOAD
    return gl;
}

void checkGlError(const GlApi& gl, const std::string& what) {
    const GLenum error = gl.GetError();
    if (error == GL_NO_ERROR) return;
    char code[16];
    std::snprintf(code, sizeof code, "0x%04x", unsigned(error));
    throw std::runtime_error(std::string("GL error ") + code + ": " + what);
}

} // namespace q3view
