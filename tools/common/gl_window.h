// gl_window.h - the SDL window with an OpenGL 3.3 core context that the game and the boxing
// viewer open (the same attributes and error messages for both). Header-only; only the GUI
// programs include it (they link SDL2).
#pragma once
#include <SDL.h>

#include <string>

namespace cli {

/// Initialises SDL (video, events, timer), opens a centred `width` x `height` window with an
/// OpenGL 3.3 core, double-buffered context and makes it current. `depth_bits` >= 0 asks for
/// that depth buffer (-1: SDL's default). On failure: false, `*error` says which SDL call
/// failed and why, and SDL is shut down again (a caller may retry with another video driver).
inline bool open_gl_window(const char* title, int width, int height, bool resizable, int depth_bits,
                           SDL_Window** window, SDL_GLContext* gl, std::string* error) {
  if (SDL_Init(SDL_INIT_VIDEO | SDL_INIT_EVENTS | SDL_INIT_TIMER) != 0) {
    *error = std::string("SDL_Init: ") + SDL_GetError();
    return false;
  }
  SDL_GL_SetAttribute(SDL_GL_CONTEXT_PROFILE_MASK, SDL_GL_CONTEXT_PROFILE_CORE);
  SDL_GL_SetAttribute(SDL_GL_CONTEXT_MAJOR_VERSION, 3);
  SDL_GL_SetAttribute(SDL_GL_CONTEXT_MINOR_VERSION, 3);
  SDL_GL_SetAttribute(SDL_GL_DOUBLEBUFFER, 1);
  if (depth_bits >= 0) SDL_GL_SetAttribute(SDL_GL_DEPTH_SIZE, depth_bits);
  Uint32 flags = SDL_WINDOW_OPENGL | SDL_WINDOW_ALLOW_HIGHDPI;
  if (resizable) flags |= SDL_WINDOW_RESIZABLE;
  *window =
      SDL_CreateWindow(title, SDL_WINDOWPOS_CENTERED, SDL_WINDOWPOS_CENTERED, width, height, flags);
  if (!*window) {
    *error = std::string("SDL_CreateWindow: ") + SDL_GetError();
    SDL_Quit();
    return false;
  }
  *gl = SDL_GL_CreateContext(*window);
  if (!*gl) {
    *error = std::string("SDL_GL_CreateContext (OpenGL 3.3 core): ") + SDL_GetError();
    SDL_DestroyWindow(*window);
    *window = nullptr;
    SDL_Quit();
    return false;
  }
  SDL_GL_MakeCurrent(*window, *gl);
  return true;
}

}  // namespace cli
