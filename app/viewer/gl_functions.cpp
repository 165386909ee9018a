#include "app/viewer/gl_functions.h"

#include <type_traits>

namespace fdof::view {

GlFunctions gl;

std::string load_gl_functions(GlProcLoader loader) {
  std::string missing;
  auto load = [&](auto& fn, const char* name) {
    fn = reinterpret_cast<std::remove_reference_t<decltype(fn)>>(loader(name));
    if (!fn) missing += (missing.empty() ? "" : ", ") + std::string(name);
  };
#define FDOF_GL(name) load(gl.name, "gl" #name)
  FDOF_GL(GetError);
  FDOF_GL(GetString);
  FDOF_GL(Viewport);
  FDOF_GL(ClearColor);
  FDOF_GL(Clear);
  FDOF_GL(Enable);
  FDOF_GL(Disable);
  FDOF_GL(GetIntegerv);
  FDOF_GL(PixelStorei);
  FDOF_GL(ReadBuffer);
  FDOF_GL(ReadPixels);
  FDOF_GL(GenTextures);
  FDOF_GL(DeleteTextures);
  FDOF_GL(BindTexture);
  FDOF_GL(ActiveTexture);
  FDOF_GL(TexImage2D);
  FDOF_GL(TexSubImage2D);
  FDOF_GL(TexParameteri);
  FDOF_GL(CreateShader);
  FDOF_GL(ShaderSource);
  FDOF_GL(CompileShader);
  FDOF_GL(GetShaderiv);
  FDOF_GL(GetShaderInfoLog);
  FDOF_GL(DeleteShader);
  FDOF_GL(CreateProgram);
  FDOF_GL(AttachShader);
  FDOF_GL(LinkProgram);
  FDOF_GL(GetProgramiv);
  FDOF_GL(GetProgramInfoLog);
  FDOF_GL(DeleteProgram);
  FDOF_GL(UseProgram);
  FDOF_GL(GetUniformLocation);
  FDOF_GL(Uniform1i);
  FDOF_GL(Uniform1f);
  FDOF_GL(Uniform2f);
  FDOF_GL(Uniform4f);
  FDOF_GL(GenVertexArrays);
  FDOF_GL(BindVertexArray);
  FDOF_GL(DeleteVertexArrays);
  FDOF_GL(DrawArrays);
  FDOF_GL(GenBuffers);
  FDOF_GL(DeleteBuffers);
  FDOF_GL(BindBuffer);
  FDOF_GL(BufferData);
  FDOF_GL(VertexAttribPointer);
  FDOF_GL(EnableVertexAttribArray);
  FDOF_GL(GenFramebuffers);
  FDOF_GL(DeleteFramebuffers);
  FDOF_GL(BindFramebuffer);
  FDOF_GL(FramebufferTexture2D);
  FDOF_GL(CheckFramebufferStatus);
#undef FDOF_GL
  return missing;
}

}  // namespace fdof::view
