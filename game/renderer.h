// renderer.h - OpenGL 3.3 core drawing for the game: the crowd as instanced discs (one draw
// call for every agent), and a batch of world-space triangles for obstacles, zones, ink,
// paths and Gaussian ellipses. Needs a current GL 3.3 core context.
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "camera.h"
#include "sim/types.h"

namespace game {

/// RGBA colour, 8 bits per channel.
struct Rgba {
  std::uint8_t r = 255, g = 255, b = 255, a = 255;
};
Rgba squad_color(int squad);  ///< distinct colour per squad / group id (-1 = grey)
Rgba with_alpha(Rgba c, std::uint8_t a);

class Renderer {
 public:
  /// Compiles the shaders and creates the buffers. Returns false with a message on failure.
  bool init(std::string* error);
  void shutdown();

  /// Starts a frame: clears to the background colour, sets the camera.
  void begin(const Camera& cam);

  // World-space shapes, batched until flush(). Widths in pixels (kept constant on zoom).
  void triangle(sim::Vec2 a, sim::Vec2 b, sim::Vec2 c, Rgba col);
  void quad(sim::Vec2 a, sim::Vec2 b, sim::Vec2 c, sim::Vec2 d, Rgba col);
  void line(sim::Vec2 a, sim::Vec2 b, float width_px, Rgba col);
  void polyline(const std::vector<sim::Vec2>& pts, float width_px, Rgba col, bool closed = false);
  /// Filled simple polygon (any winding, may be concave: ear clipping).
  void polygon(const std::vector<sim::Vec2>& pts, Rgba col);
  void disc(sim::Vec2 c, double radius_m, Rgba col, int segments = 24);
  /// Ellipse of a 2-D Gaussian: the `sigmas`-sigma contour, filled and/or outlined.
  void gaussian_ellipse(sim::Vec2 mean, double cxx, double cxy, double cyy, double sigmas,
                        Rgba fill, Rgba outline, float outline_px = 1.5f);
  void grid(sim::Vec2 lo, sim::Vec2 hi, double spacing, Rgba col);
  /// Draws the batched shapes (call before agents so agents are on top, or after for overlays).
  void flush();

  /// Fills the window-pixel rectangle spanned by corners a and b (any order; clipped to the
  /// window) with an opaque colour: a scissored glClear, far cheaper than a blended quad.
  void clear_rect(sim::Vec2 a, sim::Vec2 b, Rgba col);
  /// Static geometry (scene ground, grid, zones, obstacles): `fill` issues shape calls, which
  /// are uploaded once to a static buffer instead of the per-frame batch. Rebuild when the
  /// scene or the zoom (line widths are in pixels) changes; `key` says when.
  void build_static(const std::string& key, const std::function<void()>& fill);
  const std::string& static_key() const { return static_key_; }
  /// Draws the static geometry (one draw call).
  void draw_static();

  /// The crowd: one draw call. colors.size() == positions.size(). Buffers keep their size
  /// between frames (no reallocation); colours are uploaded only when changed. Level of detail:
  /// agents smaller than kSpriteMaxRadiusPx on screen are point sprites (one vertex each);
  /// larger ones instanced quads with a nose towards their heading (from `velocities`, if
  /// given with one per agent).
  void agents(const std::vector<sim::Vec2>& positions, const std::vector<Rgba>& colors,
              double radius_m, const std::vector<sim::Vec2>* velocities = nullptr);
  /// Radius on screen, pixels, below which agents are drawn as point sprites.
  static constexpr float kSpriteMaxRadiusPx = 6.0f;
  /// Whether the last agents() call drew point sprites (else quads with headings).
  bool last_agents_sprites() const { return last_agents_sprites_; }

  int draw_calls() const { return draw_calls_; }

 private:
  struct Vertex {
    float x, y;
    Rgba c;
  };
  std::vector<Vertex> tris_;
  std::vector<float> inst_pos_;
  std::vector<float> inst_head_;  // unit headings (quads only)
  std::vector<Rgba> inst_col_;    // colours last uploaded
  size_t inst_capacity_ = 0;      // agents the instance buffers hold
  unsigned static_vao_ = 0, static_vbo_ = 0;
  int static_count_ = 0;
  std::string static_key_;
  unsigned shape_prog_ = 0, agent_prog_ = 0;
  unsigned shape_vao_ = 0, shape_vbo_ = 0;
  unsigned agent_vao_ = 0, quad_vbo_ = 0, inst_pos_vbo_ = 0, inst_col_vbo_ = 0;
  unsigned inst_head_vbo_ = 0, point_prog_ = 0, point_vao_ = 0;
  int shape_mvp_loc_ = -1, agent_mvp_loc_ = -1, agent_radius_loc_ = -1, agent_px_loc_ = -1;
  int point_mvp_loc_ = -1, point_px_loc_ = -1;
  bool last_agents_sprites_ = false;
  float mvp_[16] = {};
  double m_per_px_ = 0.1;
  int vp_w_ = 0, vp_h_ = 0;
  int draw_calls_ = 0;
};

}  // namespace game
