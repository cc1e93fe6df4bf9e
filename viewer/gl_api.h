// The OpenGL 3.3 core functions q3view uses, as a table of pointers filled through a get-proc-address
// function (glfwGetProcAddress for the window, OSMesaGetProcAddress off screen), so one renderer serves both
// and nothing links libGL. Calls read `gl.Clear(GL_COLOR_BUFFER_BIT)`.
#pragma once

#include <GL/glcorearb.h>

#include <string>

namespace q3view {

// X(Name, NAME): the function glName of type PFNGLNAMEPROC.
#define Q3VIEW_GL_FUNCTIONS(X)                                                                               \
    X(ActiveTexture, ACTIVETEXTURE)                                                                          \
    X(AttachShader, ATTACHSHADER)                                                                            \
    X(BindBuffer, BINDBUFFER)                                                                                \
    X(BindFramebuffer, BINDFRAMEBUFFER)                                                                      \
    X(BindRenderbuffer, BINDRENDERBUFFER)                                                                    \
    X(BindTexture, BINDTEXTURE)                                                                              \
    X(BindVertexArray, BINDVERTEXARRAY)                                                                      \
    X(BlendFunc, BLENDFUNC)                                                                                  \
    X(BufferData, BUFFERDATA)                                                                                \
    X(CheckFramebufferStatus, CHECKFRAMEBUFFERSTATUS)                                                        \
    X(Clear, CLEAR)                                                                                          \
    X(ClearColor, CLEARCOLOR)                                                                                \
    X(ColorMask, COLORMASK)                                                                                  \
    X(CompileShader, COMPILESHADER)                                                                          \
    X(CopyTexSubImage2D, COPYTEXSUBIMAGE2D)                                                                  \
    X(CreateProgram, CREATEPROGRAM)                                                                          \
    X(CreateShader, CREATESHADER)                                                                            \
    X(CullFace, CULLFACE)                                                                                    \
    X(DeleteBuffers, DELETEBUFFERS)                                                                          \
    X(DeleteFramebuffers, DELETEFRAMEBUFFERS)                                                                \
    X(DeleteProgram, DELETEPROGRAM)                                                                          \
    X(DeleteRenderbuffers, DELETERENDERBUFFERS)                                                              \
    X(DeleteShader, DELETESHADER)                                                                            \
    X(DeleteTextures, DELETETEXTURES)                                                                        \
    X(DeleteVertexArrays, DELETEVERTEXARRAYS)                                                                \
    X(DepthFunc, DEPTHFUNC)                                                                                  \
    X(DepthMask, DEPTHMASK)                                                                                  \
    X(Disable, DISABLE)                                                                                      \
    X(DrawArrays, DRAWARRAYS)                                                                                \
    X(DrawElements, DRAWELEMENTS)                                                                            \
    X(Enable, ENABLE)                                                                                        \
    X(EnableVertexAttribArray, ENABLEVERTEXATTRIBARRAY)                                                      \
    X(Finish, FINISH)                                                                                        \
    X(FramebufferRenderbuffer, FRAMEBUFFERRENDERBUFFER)                                                      \
    X(GenBuffers, GENBUFFERS)                                                                                \
    X(GenFramebuffers, GENFRAMEBUFFERS)                                                                      \
    X(GenRenderbuffers, GENRENDERBUFFERS)                                                                    \
    X(GenTextures, GENTEXTURES)                                                                              \
    X(GenVertexArrays, GENVERTEXARRAYS)                                                                      \
    X(GenerateMipmap, GENERATEMIPMAP)                                                                        \
    X(GetError, GETERROR)                                                                                    \
    X(GetProgramInfoLog, GETPROGRAMINFOLOG)                                                                  \
    X(GetProgramiv, GETPROGRAMIV)                                                                            \
    X(GetShaderInfoLog, GETSHADERINFOLOG)                                                                    \
    X(GetShaderiv, GETSHADERIV)                                                                              \
    X(GetString, GETSTRING)                                                                                  \
    X(GetUniformLocation, GETUNIFORMLOCATION)                                                                \
    X(LinkProgram, LINKPROGRAM)                                                                              \
    X(PixelStorei, PIXELSTOREI)                                                                              \
    X(PolygonMode, POLYGONMODE)                                                                              \
    X(PolygonOffset, POLYGONOFFSET)                                                                          \
    X(ReadPixels, READPIXELS)                                                                                \
    X(RenderbufferStorage, RENDERBUFFERSTORAGE)                                                              \
    X(ShaderSource, SHADERSOURCE)                                                                            \
    X(TexImage2D, TEXIMAGE2D)                                                                                \
    X(TexImage3D, TEXIMAGE3D)                                                                                \
    X(TexParameteri, TEXPARAMETERI)                                                                          \
    X(Uniform1f, UNIFORM1F)                                                                                  \
    X(Uniform1i, UNIFORM1I)                                                                                  \
    X(Uniform1iv, UNIFORM1IV)                                                                                \
    X(Uniform2f, UNIFORM2F)                                                                                  \
    X(Uniform2fv, UNIFORM2FV)                                                                                \
    X(Uniform3f, UNIFORM3F)                                                                                  \
    X(Uniform3fv, UNIFORM3FV)                                                                                \
    X(Uniform4f, UNIFORM4F)                                                                                  \
    X(UniformMatrix4fv, UNIFORMMATRIX4FV)                                                                    \
    X(UseProgram, USEPROGRAM)                                                                                \
    X(VertexAttribIPointer, VERTEXATTRIBIPOINTER)                                                            \
    X(VertexAttribPointer, VERTEXATTRIBPOINTER)                                                              \
    X(Viewport, VIEWPORT)

using GlProc = void (*)();
using GetGlProcAddress = GlProc (*)(const char* name);

struct GlApi {
#define Q3VIEW_GL_MEMBER(Name, NAME) PFNGL##NAME##PROC Name = nullptr;
    Q3VIEW_GL_FUNCTIONS(Q3VIEW_GL_MEMBER)
#undef Q3VIEW_GL_MEMBER

    // Fills every entry from the current context; throws std::runtime_error naming the first missing one.
    static GlApi load(GetGlProcAddress getProcAddress);
};

// Throws std::runtime_error("GL error 0x…: what") when glGetError reports one.
void checkGlError(const GlApi& gl, const std::string& what);

} // namespace q3view
