// The OpenGL 3.3 core entry points the renderer uses, resolved per context
// through eglGetProcAddress (no GL loader library, no link against libGL).
#pragma once

#include <GL/glcorearb.h>

#include <string>

#include "datnav/render/egl_context.h"

namespace datnav::render {

#define DATNAV_GL_FUNCTIONS(X)                                                            \
  X(PFNGLGETERRORPROC, GetError, glGetError)                                              \
  X(PFNGLGETSTRINGPROC, GetString, glGetString)                                           \
  X(PFNGLENABLEPROC, Enable, glEnable)                                                    \
  X(PFNGLDISABLEPROC, Disable, glDisable)                                                 \
  X(PFNGLDEPTHFUNCPROC, DepthFunc, glDepthFunc)                                           \
  X(PFNGLCULLFACEPROC, CullFace, glCullFace)                                              \
  X(PFNGLFRONTFACEPROC, FrontFace, glFrontFace)                                           \
  X(PFNGLVIEWPORTPROC, Viewport, glViewport)                                              \
  X(PFNGLPIXELSTOREIPROC, PixelStorei, glPixelStorei)                                     \
  X(PFNGLREADPIXELSPROC, ReadPixels, glReadPixels)                                        \
  X(PFNGLREADBUFFERPROC, ReadBuffer, glReadBuffer)                                        \
  X(PFNGLDRAWBUFFERSPROC, DrawBuffers, glDrawBuffers)                                     \
  X(PFNGLCLEARBUFFERFVPROC, ClearBufferfv, glClearBufferfv)                               \
  X(PFNGLCLEARBUFFERIVPROC, ClearBufferiv, glClearBufferiv)                               \
  X(PFNGLFINISHPROC, Finish, glFinish)                                                    \
  X(PFNGLGENBUFFERSPROC, GenBuffers, glGenBuffers)                                        \
  X(PFNGLDELETEBUFFERSPROC, DeleteBuffers, glDeleteBuffers)                               \
  X(PFNGLBINDBUFFERPROC, BindBuffer, glBindBuffer)                                        \
  X(PFNGLBUFFERDATAPROC, BufferData, glBufferData)                                        \
  X(PFNGLBUFFERSUBDATAPROC, BufferSubData, glBufferSubData)                               \
  X(PFNGLGENVERTEXARRAYSPROC, GenVertexArrays, glGenVertexArrays)                         \
  X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray, glBindVertexArray)                         \
  X(PFNGLVERTEXATTRIBPOINTERPROC, VertexAttribPointer, glVertexAttribPointer)             \
  X(PFNGLVERTEXATTRIBIPOINTERPROC, VertexAttribIPointer, glVertexAttribIPointer)          \
  X(PFNGLENABLEVERTEXATTRIBARRAYPROC, EnableVertexAttribArray, glEnableVertexAttribArray) \
  X(PFNGLCREATESHADERPROC, CreateShader, glCreateShader)                                  \
  X(PFNGLDELETESHADERPROC, DeleteShader, glDeleteShader)                                  \
  X(PFNGLSHADERSOURCEPROC, ShaderSource, glShaderSource)                                  \
  X(PFNGLCOMPILESHADERPROC, CompileShader, glCompileShader)                               \
  X(PFNGLGETSHADERIVPROC, GetShaderiv, glGetShaderiv)                                     \
  X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog, glGetShaderInfoLog)                      \
  X(PFNGLCREATEPROGRAMPROC, CreateProgram, glCreateProgram)                               \
  X(PFNGLATTACHSHADERPROC, AttachShader, glAttachShader)                                  \
  X(PFNGLBINDATTRIBLOCATIONPROC, BindAttribLocation, glBindAttribLocation)                \
  X(PFNGLBINDFRAGDATALOCATIONPROC, BindFragDataLocation, glBindFragDataLocation)          \
  X(PFNGLLINKPROGRAMPROC, LinkProgram, glLinkProgram)                                     \
  X(PFNGLGETPROGRAMIVPROC, GetProgramiv, glGetProgramiv)                                  \
  X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog, glGetProgramInfoLog)                   \
  X(PFNGLUSEPROGRAMPROC, UseProgram, glUseProgram)                                        \
  X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation, glGetUniformLocation)                \
  X(PFNGLUNIFORMMATRIX4FVPROC, UniformMatrix4fv, glUniformMatrix4fv)                      \
  X(PFNGLUNIFORM3FVPROC, Uniform3fv, glUniform3fv)                                        \
  X(PFNGLUNIFORM1IPROC, Uniform1i, glUniform1i)                                           \
  X(PFNGLUNIFORM1FPROC, Uniform1f, glUniform1f)                                           \
  X(PFNGLGENTEXTURESPROC, GenTextures, glGenTextures)                                     \
  X(PFNGLBINDTEXTUREPROC, BindTexture, glBindTexture)                                     \
  X(PFNGLACTIVETEXTUREPROC, ActiveTexture, glActiveTexture)                               \
  X(PFNGLTEXIMAGE2DPROC, TexImage2D, glTexImage2D)                                        \
  X(PFNGLTEXPARAMETERIPROC, TexParameteri, glTexParameteri)                               \
  X(PFNGLGENERATEMIPMAPPROC, GenerateMipmap, glGenerateMipmap)                            \
  X(PFNGLGENFRAMEBUFFERSPROC, GenFramebuffers, glGenFramebuffers)                         \
  X(PFNGLDELETEFRAMEBUFFERSPROC, DeleteFramebuffers, glDeleteFramebuffers)                \
  X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer, glBindFramebuffer)                         \
  X(PFNGLCHECKFRAMEBUFFERSTATUSPROC, CheckFramebufferStatus, glCheckFramebufferStatus)    \
  X(PFNGLGENRENDERBUFFERSPROC, GenRenderbuffers, glGenRenderbuffers)                      \
  X(PFNGLDELETERENDERBUFFERSPROC, DeleteRenderbuffers, glDeleteRenderbuffers)             \
  X(PFNGLBINDRENDERBUFFERPROC, BindRenderbuffer, glBindRenderbuffer)                      \
  X(PFNGLRENDERBUFFERSTORAGEPROC, RenderbufferStorage, glRenderbufferStorage)             \
  X(PFNGLFRAMEBUFFERRENDERBUFFERPROC, FramebufferRenderbuffer, glFramebufferRenderbuffer) \
  X(PFNGLDRAWELEMENTSPROC, DrawElements, glDrawElements)                                  \
  X(PFNGLMULTIDRAWELEMENTSPROC, MultiDrawElements, glMultiDrawElements)

struct Gl {
#define DATNAV_GL_MEMBER(type, member, name) type member = nullptr;
  DATNAV_GL_FUNCTIONS(DATNAV_GL_MEMBER)
#undef DATNAV_GL_MEMBER

  // Resolves every entry point; returns the name of the first missing one, or "".
  std::string load(const EglContext& context) {
#define DATNAV_GL_LOAD(type, member, name)                        \
  (member) = reinterpret_cast<type>(context.proc_address(#name)); \
  if (!(member)) return #name;
    DATNAV_GL_FUNCTIONS(DATNAV_GL_LOAD)
#undef DATNAV_GL_LOAD
    return "";
  }
};

}  // namespace datnav::render
