/* src/render/gl_int.h — the OpenGL and OSMesa entry points the renderer calls, in one table
 * loaded from the OSMesa library at the first fsp_renderer_create (fspi_gl_load), not at
 * the program's start: libOSMesa brings libLLVM, whose loading costs every run of a program
 * linked with it 0.06 s of CPU (2 s under valgrind), drawing or not. */
#ifndef FSP_RENDER_GL_INT_H
#define FSP_RENDER_GL_INT_H

#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>

#include "facespline/diag.h"

/* X(return type, name, parameter types): every function of the library render.c calls. A
 * function missing here does not link (the renderer's link line has no -lOSMesa), and
 * gl_load.c checks each entry's type against Mesa's own prototype. */
#define FSPI_GL_FUNCS(X) \
    X(OSMesaContext, OSMesaCreateContextAttribs, (const int *, OSMesaContext))                               \
    X(void, OSMesaDestroyContext, (OSMesaContext))                                                           \
    X(OSMesaContext, OSMesaGetCurrentContext, (void))                                                        \
    X(GLboolean, OSMesaMakeCurrent, (OSMesaContext, void *, GLenum, GLsizei, GLsizei))                       \
    X(void, glActiveTexture, (GLenum))                                                                       \
    X(void, glAttachShader, (GLuint, GLuint))                                                                \
    X(void, glBindAttribLocation, (GLuint, GLuint, const GLchar *))                                          \
    X(void, glBindBuffer, (GLenum, GLuint))                                                                  \
    X(void, glBindFragDataLocation, (GLuint, GLuint, const GLchar *))                                        \
    X(void, glBindFramebuffer, (GLenum, GLuint))                                                             \
    X(void, glBindRenderbuffer, (GLenum, GLuint))                                                            \
    X(void, glBindTexture, (GLenum, GLuint))                                                                 \
    X(void, glBindVertexArray, (GLuint))                                                                     \
    X(void, glBlitFramebuffer, (GLint, GLint, GLint, GLint, GLint, GLint, GLint, GLint, GLbitfield, GLenum)) \
    X(void, glBufferData, (GLenum, GLsizeiptr, const void *, GLenum))                                        \
    X(GLenum, glCheckFramebufferStatus, (GLenum))                                                            \
    X(void, glClear, (GLbitfield))                                                                           \
    X(void, glClearColor, (GLclampf, GLclampf, GLclampf, GLclampf))                                          \
    X(void, glClearDepth, (GLclampd))                                                                        \
    X(void, glCompileShader, (GLuint))                                                                       \
    X(GLuint, glCreateProgram, (void))                                                                       \
    X(GLuint, glCreateShader, (GLenum))                                                                      \
    X(void, glDeleteBuffers, (GLsizei, const GLuint *))                                                      \
    X(void, glDeleteFramebuffers, (GLsizei, const GLuint *))                                                 \
    X(void, glDeleteProgram, (GLuint))                                                                       \
    X(void, glDeleteRenderbuffers, (GLsizei, const GLuint *))                                                \
    X(void, glDeleteShader, (GLuint))                                                                        \
    X(void, glDeleteTextures, (GLsizei, const GLuint *))                                                     \
    X(void, glDeleteVertexArrays, (GLsizei, const GLuint *))                                                 \
    X(void, glDepthFunc, (GLenum))                                                                           \
    X(void, glDisable, (GLenum))                                                                             \
    X(void, glDrawArrays, (GLenum, GLint, GLsizei))                                                          \
    X(void, glDrawElements, (GLenum, GLsizei, GLenum, const GLvoid *))                                       \
    X(void, glEnable, (GLenum))                                                                              \
    X(void, glEnableVertexAttribArray, (GLuint))                                                             \
    X(void, glFinish, (void))                                                                                \
    X(void, glFlush, (void))                                                                                 \
    X(void, glFramebufferRenderbuffer, (GLenum, GLenum, GLenum, GLuint))                                     \
    X(void, glFrontFace, (GLenum))                                                                           \
    X(void, glGenBuffers, (GLsizei, GLuint *))                                                               \
    X(void, glGenFramebuffers, (GLsizei, GLuint *))                                                          \
    X(void, glGenRenderbuffers, (GLsizei, GLuint *))                                                         \
    X(void, glGenTextures, (GLsizei, GLuint *))                                                              \
    X(void, glGenVertexArrays, (GLsizei, GLuint *))                                                          \
    X(void, glGenerateMipmap, (GLenum))                                                                      \
    X(GLenum, glGetError, (void))                                                                            \
    X(void, glGetIntegerv, (GLenum, GLint *))                                                                \
    X(void, glGetProgramInfoLog, (GLuint, GLsizei, GLsizei *, GLchar *))                                     \
    X(void, glGetProgramiv, (GLuint, GLenum, GLint *))                                                       \
    X(void, glGetShaderInfoLog, (GLuint, GLsizei, GLsizei *, GLchar *))                                      \
    X(void, glGetShaderiv, (GLuint, GLenum, GLint *))                                                        \
    X(const GLubyte *, glGetString, (GLenum))                                                                \
    X(GLint, glGetUniformLocation, (GLuint, const GLchar *))                                                 \
    X(void, glLinkProgram, (GLuint))                                                                         \
    X(void, glPixelStorei, (GLenum, GLint))                                                                  \
    X(void, glReadBuffer, (GLenum))                                                                          \
    X(void, glReadPixels, (GLint, GLint, GLsizei, GLsizei, GLenum, GLenum, GLvoid *))                        \
    X(void, glRenderbufferStorage, (GLenum, GLenum, GLsizei, GLsizei))                                       \
    X(void, glRenderbufferStorageMultisample, (GLenum, GLsizei, GLenum, GLsizei, GLsizei))                   \
    X(void, glShaderSource, (GLuint, GLsizei, const GLchar *const *, const GLint *))                         \
    X(void, glTexImage2D, (GLenum, GLint, GLint, GLsizei, GLsizei, GLint, GLenum, GLenum, const GLvoid *))   \
    X(void, glTexParameteri, (GLenum, GLenum, GLint))                                                        \
    X(void, glUniform1i, (GLint, GLint))                                                                     \
    X(void, glUniform3fv, (GLint, GLsizei, const GLfloat *))                                                 \
    X(void, glUniformMatrix4fv, (GLint, GLsizei, GLboolean, const GLfloat *))                                \
    X(void, glUseProgram, (GLuint))                                                                          \
    X(void, glVertexAttribPointer, (GLuint, GLint, GLenum, GLboolean, GLsizei, const void *))                \
    X(void, glViewport, (GLint, GLint, GLsizei, GLsizei))

typedef struct fspi_gl_table {
#define FSPI_GL_MEMBER(ret, name, params) ret (GLAPIENTRY *name) params;
    FSPI_GL_FUNCS(FSPI_GL_MEMBER)
#undef FSPI_GL_MEMBER
} fspi_gl_table;

/* The table, filled by the first fspi_gl_load that succeeds; read it only after one has. */
extern fspi_gl_table fspi_gl;

/* The library named by the environment variable FSP_OSMESA_LIBRARY, or FSPI_OSMESA_SONAME
 * (config.mk's OSMESA_SONAME), and every entry of fspi_gl from it: loaded once per process,
 * whichever thread comes first. Returns 0, or -1 with diag (when not NULL) naming the
 * library and what failed (it cannot be opened, or lacks a function); a failure is the
 * same at every later call. */
int fspi_gl_load(fsp_diag *diag);

#endif
