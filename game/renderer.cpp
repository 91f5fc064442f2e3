// renderer.cpp - see renderer.h.
// [SECTION] Colours
// [SECTION] Shaders
// [SECTION] Renderer: shapes batch (+ static geometry)
// [SECTION] Renderer: instanced agents
#include "renderer.h"

#include <GL/glcorearb.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>

namespace game {

// [SECTION] Colours
Rgba squad_color(int squad) {
  static const Rgba kPalette[] = {{66, 135, 245, 255}, {245, 130, 48, 255}, {60, 180, 75, 255},
                                  {230, 25, 75, 255},  {145, 30, 180, 255}, {70, 240, 240, 255},
                                  {240, 50, 230, 255}, {210, 245, 60, 255}, {250, 190, 212, 255},
                                  {0, 128, 128, 255}};
  if (squad < 0) return {170, 170, 170, 255};
  return kPalette[squad % 10];
}
Rgba with_alpha(Rgba c, std::uint8_t a) {
  c.a = a;
  return c;
}

// [SECTION] Shaders
namespace {
const char* kShapeVs = R"(#version 330 core
layout(location = 0) in vec2 a_pos;
layout(location = 1) in vec4 a_col;
uniform mat4 u_mvp;
out vec4 v_col;
void main() { v_col = a_col; gl_Position = u_mvp * vec4(a_pos, 0.0, 1.0); }
)";
const char* kShapeFs = R"(#version 330 core
in vec4 v_col;
out vec4 o_col;
void main() { o_col = v_col; }
)";
// Agents, zoomed in: a unit quad per instance, shaded as a disc with a dark rim (anti-aliased
// edge) and a light nose towards the agent's heading (i_head: unit vector, or zero standing).
const char* kAgentVs = R"(#version 330 core
layout(location = 0) in vec2 a_corner;
layout(location = 1) in vec2 i_pos;
layout(location = 2) in vec4 i_col;
layout(location = 3) in vec2 i_head;
uniform mat4 u_mvp;
uniform float u_radius;
out vec2 v_uv;
out vec4 v_col;
out vec2 v_head;
void main() {
  v_uv = a_corner; v_col = i_col; v_head = i_head;
  gl_Position = u_mvp * vec4(i_pos + a_corner * u_radius, 0.0, 1.0);
}
)";
const char* kAgentFs = R"(#version 330 core
in vec2 v_uv;
in vec4 v_col;
in vec2 v_head;
uniform float u_px;   // radius in pixels, for the anti-aliasing width
out vec4 o_col;
void main() {
  float r = length(v_uv);
  float aa = 1.5 / max(u_px, 1.0);
  float alpha = 1.0 - smoothstep(1.0 - aa, 1.0, r);
  if (alpha <= 0.0) discard;
  float rim = smoothstep(0.62, 0.78, r);
  vec3 c = mix(v_col.rgb, v_col.rgb * 0.35, rim);
  float nose = 1.0 - smoothstep(0.22, 0.22 + aa, length(v_uv - 0.5 * v_head));
  c = mix(c, vec3(1.0), 0.75 * nose * step(0.5, dot(v_head, v_head)));
  o_col = vec4(c, v_col.a * alpha);
}
)";
// Agents, zoomed out (a few pixels each): one point sprite per agent, the same disc and rim
// without the heading. One vertex instead of six, one primitive instead of two.
const char* kAgentPointVs = R"(#version 330 core
layout(location = 1) in vec2 i_pos;
layout(location = 2) in vec4 i_col;
uniform mat4 u_mvp;
uniform float u_px;
out vec4 v_col;
void main() {
  v_col = i_col;
  gl_Position = u_mvp * vec4(i_pos, 0.0, 1.0);
  gl_PointSize = 2.0 * u_px;
}
)";
const char* kAgentPointFs = R"(#version 330 core
in vec4 v_col;
uniform float u_px;
out vec4 o_col;
void main() {
  vec2 uv = gl_PointCoord * 2.0 - 1.0;
  float r = length(uv);
  float aa = 1.5 / max(u_px, 1.0);
  float alpha = 1.0 - smoothstep(1.0 - aa, 1.0, r);
  if (alpha <= 0.0) discard;
  float rim = smoothstep(0.62, 0.78, r);
  o_col = vec4(mix(v_col.rgb, v_col.rgb * 0.35, rim), v_col.a * alpha);
}
)";

/// `object` (a shader or a program) if its `status` (compile or link) is set; else 0, the
/// object deleted and `error` = `what` + the info log. The getters and the deleter are the
/// shader's or the program's.
template <class GetStatus, class GetLog, class Delete>
unsigned built(GLuint object, GLenum status, GetStatus get_status, GetLog get_log, Delete del,
               const char* what, std::string* error) {
  GLint ok = 0;
  get_status(object, status, &ok);
  if (ok) return object;
  char log[1024];
  get_log(object, sizeof log, nullptr, log);
  *error = std::string(what) + log;
  del(object);
  return 0;
}

unsigned compile(GLenum type, const char* src, std::string* error) {
  GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  return built(s, GL_COMPILE_STATUS, glGetShaderiv, glGetShaderInfoLog, glDeleteShader,
               "shader compile failed: ", error);
}

unsigned link_program(const char* vs, const char* fs, std::string* error) {
  GLuint v = compile(GL_VERTEX_SHADER, vs, error);
  if (!v) return 0;
  GLuint f = compile(GL_FRAGMENT_SHADER, fs, error);
  if (!f) return 0;
  GLuint p = glCreateProgram();
  glAttachShader(p, v);
  glAttachShader(p, f);
  glLinkProgram(p);
  glDeleteShader(v);
  glDeleteShader(f);
  return built(p, GL_LINK_STATUS, glGetProgramiv, glGetProgramInfoLog, glDeleteProgram,
               "shader link failed: ", error);
}
/// A vertex array over a new buffer of vertices of `stride` bytes (attribute 0: two floats of
/// position, 1: four bytes of colour at `colour_offset`); left bound.
void vertex_array(GLuint* vao, GLuint* vbo, GLsizei stride, std::size_t colour_offset) {
  glGenVertexArrays(1, vao);
  glGenBuffers(1, vbo);
  glBindVertexArray(*vao);
  glBindBuffer(GL_ARRAY_BUFFER, *vbo);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, stride, nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 4, GL_UNSIGNED_BYTE, GL_TRUE, stride,
                        reinterpret_cast<void*>(colour_offset));
}
}  // namespace

bool Renderer::init(std::string* error) {
  shape_prog_ = link_program(kShapeVs, kShapeFs, error);
  agent_prog_ = link_program(kAgentVs, kAgentFs, error);
  point_prog_ = link_program(kAgentPointVs, kAgentPointFs, error);
  if (!shape_prog_ || !agent_prog_ || !point_prog_) return false;
  shape_mvp_loc_ = glGetUniformLocation(shape_prog_, "u_mvp");
  agent_mvp_loc_ = glGetUniformLocation(agent_prog_, "u_mvp");
  agent_radius_loc_ = glGetUniformLocation(agent_prog_, "u_radius");
  agent_px_loc_ = glGetUniformLocation(agent_prog_, "u_px");
  point_mvp_loc_ = glGetUniformLocation(point_prog_, "u_mvp");
  point_px_loc_ = glGetUniformLocation(point_prog_, "u_px");

  vertex_array(&shape_vao_, &shape_vbo_, sizeof(Vertex), offsetof(Vertex, c));
  vertex_array(&static_vao_, &static_vbo_, sizeof(Vertex), offsetof(Vertex, c));

  const float corners[] = {-1, -1, 1, -1, 1, 1, -1, -1, 1, 1, -1, 1};
  glGenVertexArrays(1, &agent_vao_);
  glGenBuffers(1, &quad_vbo_);
  glGenBuffers(1, &inst_pos_vbo_);
  glGenBuffers(1, &inst_col_vbo_);
  glGenBuffers(1, &inst_head_vbo_);
  glBindVertexArray(agent_vao_);
  glBindBuffer(GL_ARRAY_BUFFER, quad_vbo_);
  glBufferData(GL_ARRAY_BUFFER, sizeof corners, corners, GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 0, nullptr);
  glBindBuffer(GL_ARRAY_BUFFER, inst_pos_vbo_);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, 0, nullptr);
  glVertexAttribDivisor(1, 1);
  glBindBuffer(GL_ARRAY_BUFFER, inst_col_vbo_);
  glEnableVertexAttribArray(2);
  glVertexAttribPointer(2, 4, GL_UNSIGNED_BYTE, GL_TRUE, 0, nullptr);
  glVertexAttribDivisor(2, 1);
  glBindBuffer(GL_ARRAY_BUFFER, inst_head_vbo_);
  glEnableVertexAttribArray(3);
  glVertexAttribPointer(3, 2, GL_FLOAT, GL_FALSE, 0, nullptr);
  glVertexAttribDivisor(3, 1);
  // The same position and colour buffers as plain vertex attributes, for point sprites.
  glGenVertexArrays(1, &point_vao_);
  glBindVertexArray(point_vao_);
  glBindBuffer(GL_ARRAY_BUFFER, inst_pos_vbo_);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, 0, nullptr);
  glBindBuffer(GL_ARRAY_BUFFER, inst_col_vbo_);
  glEnableVertexAttribArray(2);
  glVertexAttribPointer(2, 4, GL_UNSIGNED_BYTE, GL_TRUE, 0, nullptr);
  glBindVertexArray(0);
  glEnable(GL_PROGRAM_POINT_SIZE);  // gl_PointSize from the point sprites' vertex shader
  return true;
}

void Renderer::shutdown() {
  if (shape_prog_) glDeleteProgram(shape_prog_);
  if (agent_prog_) glDeleteProgram(agent_prog_);
  if (point_prog_) glDeleteProgram(point_prog_);
  GLuint bufs[] = {shape_vbo_,    quad_vbo_,      inst_pos_vbo_,
                   inst_col_vbo_, inst_head_vbo_, static_vbo_};
  glDeleteBuffers(6, bufs);
  GLuint vaos[] = {shape_vao_, agent_vao_, static_vao_, point_vao_};
  glDeleteVertexArrays(4, vaos);
  shape_prog_ = agent_prog_ = point_prog_ = 0;
}

void Renderer::begin(const Camera& cam) {
  cam.matrix(mvp_);
  m_per_px_ = cam.world_per_px();
  draw_calls_ = 0;
  glViewport(0, 0, cam.width, cam.height);
  vp_w_ = cam.width;
  vp_h_ = cam.height;
  glClearColor(0.11f, 0.12f, 0.14f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
}

// [SECTION] Renderer: shapes batch
void Renderer::triangle(sim::Vec2 a, sim::Vec2 b, sim::Vec2 c, Rgba col) {
  tris_.push_back({float(a.x), float(a.y), col});
  tris_.push_back({float(b.x), float(b.y), col});
  tris_.push_back({float(c.x), float(c.y), col});
}
void Renderer::quad(sim::Vec2 a, sim::Vec2 b, sim::Vec2 c, sim::Vec2 d, Rgba col) {
  triangle(a, b, c, col);
  triangle(a, c, d, col);
}
void Renderer::line(sim::Vec2 a, sim::Vec2 b, float width_px, Rgba col) {
  sim::Vec2 d = b - a;
  double len = sim::length(d);
  if (!(len > 1e-12)) return;
  sim::Vec2 n = sim::Vec2(-d.y, d.x) * (0.5 * width_px * m_per_px_ / len);
  quad(a + n, b + n, b - n, a - n, col);
}
void Renderer::polyline(const std::vector<sim::Vec2>& pts, float width_px, Rgba col, bool closed) {
  for (size_t i = 1; i < pts.size(); ++i) line(pts[i - 1], pts[i], width_px, col);
  if (closed && pts.size() > 2) line(pts.back(), pts.front(), width_px, col);
  // Round joints: small discs at interior vertices keep thick ink smooth.
  if (width_px > 2.5f)
    for (size_t i = 0; i < pts.size(); ++i) disc(pts[i], 0.5 * width_px * m_per_px_, col, 8);
}

void Renderer::polygon(const std::vector<sim::Vec2>& pts_in, Rgba col) {
  if (pts_in.size() < 3) return;
  std::vector<sim::Vec2> p = pts_in;
  double area = 0;
  for (size_t i = 0; i < p.size(); ++i) area += sim::cross(p[i], p[(i + 1) % p.size()]);
  if (area < 0) std::reverse(p.begin(), p.end());
  std::vector<int> idx(p.size());
  for (size_t i = 0; i < p.size(); ++i) idx[i] = static_cast<int>(i);
  // Ear clipping, O(n^3) worst case: scene polygons have few vertices.
  int guard = 0;
  while (idx.size() > 3 && guard++ < 10000) {
    bool clipped = false;
    for (size_t i = 0; i < idx.size(); ++i) {
      int i0 = idx[(i + idx.size() - 1) % idx.size()], i1 = idx[i], i2 = idx[(i + 1) % idx.size()];
      sim::Vec2 a = p[i0], b = p[i1], c = p[i2];
      if (sim::cross(b - a, c - b) <= 0) continue;  // reflex
      bool inside = false;
      for (int j : idx) {
        if (j == i0 || j == i1 || j == i2) continue;
        sim::Vec2 q = p[j];
        if (sim::cross(b - a, q - a) > 0 && sim::cross(c - b, q - b) > 0 &&
            sim::cross(a - c, q - c) > 0) {
          inside = true;
          break;
        }
      }
      if (inside) continue;
      triangle(a, b, c, col);
      idx.erase(idx.begin() + static_cast<long>(i));
      clipped = true;
      break;
    }
    if (!clipped) break;  // degenerate polygon: fall back to a fan below
  }
  for (size_t i = 1; i + 1 < idx.size(); ++i) triangle(p[idx[0]], p[idx[i]], p[idx[i + 1]], col);
}

void Renderer::disc(sim::Vec2 c, double r, Rgba col, int segments) {
  for (int i = 0; i < segments; ++i) {
    double a0 = 2 * M_PI * i / segments, a1 = 2 * M_PI * (i + 1) / segments;
    triangle(c, c + sim::Vec2(std::cos(a0), std::sin(a0)) * r,
             c + sim::Vec2(std::cos(a1), std::sin(a1)) * r, col);
  }
}

void Renderer::gaussian_ellipse(sim::Vec2 mean, double cxx, double cxy, double cyy, double sigmas,
                                Rgba fill, Rgba outline, float outline_px) {
  // Eigen-decomposition of the symmetric 2x2 covariance.
  double tr = cxx + cyy, det = cxx * cyy - cxy * cxy;
  double disc_ = std::sqrt(std::max(0.0, tr * tr / 4 - det));
  double l1 = std::max(tr / 2 + disc_, 1e-9), l2 = std::max(tr / 2 - disc_, 1e-9);
  double ang = (std::abs(cxy) > 1e-12 || std::abs(cxx - cyy) > 1e-12)
                   ? 0.5 * std::atan2(2 * cxy, cxx - cyy)
                   : 0.0;
  if (!std::isfinite(l1) || !std::isfinite(ang) || !sim::is_finite(mean)) return;
  sim::Vec2 u(std::cos(ang), std::sin(ang)), v(-u.y, u.x);
  double a = sigmas * std::sqrt(l1), b = sigmas * std::sqrt(l2);
  const int n = 40;
  std::vector<sim::Vec2> pts(n);
  for (int i = 0; i < n; ++i) {
    double t = 2 * M_PI * i / n;
    pts[i] = mean + u * (a * std::cos(t)) + v * (b * std::sin(t));
  }
  if (fill.a > 0)
    for (int i = 0; i < n; ++i) triangle(mean, pts[i], pts[(i + 1) % n], fill);
  if (outline.a > 0) polyline(pts, outline_px, outline, true);
}

void Renderer::grid(sim::Vec2 lo, sim::Vec2 hi, double spacing, Rgba col) {
  if (!(spacing > 0)) return;
  for (double x = std::ceil(lo.x / spacing) * spacing; x <= hi.x; x += spacing)
    line({x, lo.y}, {x, hi.y}, 1.0f, col);
  for (double y = std::ceil(lo.y / spacing) * spacing; y <= hi.y; y += spacing)
    line({lo.x, y}, {hi.x, y}, 1.0f, col);
}

void Renderer::flush() {
  if (tris_.empty()) return;
  glUseProgram(shape_prog_);
  glUniformMatrix4fv(shape_mvp_loc_, 1, GL_FALSE, mvp_);
  glBindVertexArray(shape_vao_);
  glBindBuffer(GL_ARRAY_BUFFER, shape_vbo_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(tris_.size() * sizeof(Vertex)),
               tris_.data(), GL_STREAM_DRAW);
  glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(tris_.size()));
  ++draw_calls_;
  glBindVertexArray(0);
  tris_.clear();
}

void Renderer::clear_rect(sim::Vec2 a, sim::Vec2 b, Rgba col) {
  const double x0 = std::clamp(std::min(a.x, b.x), 0.0, double(vp_w_));
  const double x1 = std::clamp(std::max(a.x, b.x), 0.0, double(vp_w_));
  const double y0 = std::clamp(std::min(a.y, b.y), 0.0, double(vp_h_));  // window y (down)
  const double y1 = std::clamp(std::max(a.y, b.y), 0.0, double(vp_h_));
  const int ix = static_cast<int>(std::lround(x0)), iw = static_cast<int>(std::lround(x1)) - ix;
  const int iy = static_cast<int>(std::lround(vp_h_ - y1));  // GL y (up)
  const int ih = static_cast<int>(std::lround(vp_h_ - y0)) - iy;
  if (iw <= 0 || ih <= 0) return;
  glEnable(GL_SCISSOR_TEST);
  glScissor(ix, iy, iw, ih);
  glClearColor(col.r / 255.f, col.g / 255.f, col.b / 255.f, col.a / 255.f);
  glClear(GL_COLOR_BUFFER_BIT);
  glDisable(GL_SCISSOR_TEST);
}

void Renderer::build_static(const std::string& key, const std::function<void()>& fill) {
  std::vector<Vertex> saved;
  saved.swap(tris_);
  fill();
  glBindBuffer(GL_ARRAY_BUFFER, static_vbo_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(tris_.size() * sizeof(Vertex)),
               tris_.data(), GL_STATIC_DRAW);
  static_count_ = static_cast<int>(tris_.size());
  tris_.swap(saved);
  static_key_ = key;
}

void Renderer::draw_static() {
  if (static_count_ == 0) return;
  glUseProgram(shape_prog_);
  glUniformMatrix4fv(shape_mvp_loc_, 1, GL_FALSE, mvp_);
  glBindVertexArray(static_vao_);
  glDrawArrays(GL_TRIANGLES, 0, static_count_);
  ++draw_calls_;
  glBindVertexArray(0);
}

// [SECTION] Renderer: instanced agents
void Renderer::agents(const std::vector<sim::Vec2>& positions, const std::vector<Rgba>& colors,
                      double radius_m, const std::vector<sim::Vec2>* velocities) {
  // Programmer error: one colour per agent. Fix the caller to fill `colors` in step.
  if (positions.empty() || colors.size() != positions.size()) return;
  const size_t n = positions.size();
  const float r_px = static_cast<float>(radius_m / m_per_px_);
  last_agents_sprites_ = r_px < kSpriteMaxRadiusPx;
  const bool heads = !last_agents_sprites_ && velocities && velocities->size() == n;
  inst_pos_.resize(n * 2);
  for (size_t i = 0; i < n; ++i) {
    inst_pos_[2 * i] = static_cast<float>(positions[i].x);
    inst_pos_[2 * i + 1] = static_cast<float>(positions[i].y);
  }
  if (!last_agents_sprites_) {
    // Headings (zoomed in only): the unit velocity, zero below 0.05 m/s (standing: no nose).
    inst_head_.assign(n * 2, 0.0f);
    for (size_t i = 0; heads && i < n; ++i) {
      const sim::Vec2 v = (*velocities)[i];
      const double l = sim::length(v);
      if (!(l > 0.05) || !std::isfinite(l)) continue;
      inst_head_[2 * i] = static_cast<float>(v.x / l);
      inst_head_[2 * i + 1] = static_cast<float>(v.y / l);
    }
  }
  bool colours_changed = true;
  if (n > inst_capacity_) {
    // Grow the instance buffers (with room, so a slowly growing crowd does not reallocate).
    inst_capacity_ = std::max<size_t>(n, inst_capacity_ + inst_capacity_ / 2);
    glBindBuffer(GL_ARRAY_BUFFER, inst_pos_vbo_);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(inst_capacity_ * 2 * sizeof(float)),
                 nullptr, GL_DYNAMIC_DRAW);
    glBindBuffer(GL_ARRAY_BUFFER, inst_col_vbo_);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(inst_capacity_ * sizeof(Rgba)), nullptr,
                 GL_DYNAMIC_DRAW);
    glBindBuffer(GL_ARRAY_BUFFER, inst_head_vbo_);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(inst_capacity_ * 2 * sizeof(float)),
                 nullptr, GL_DYNAMIC_DRAW);
  } else {
    colours_changed = inst_col_.size() != n ||
                      std::memcmp(inst_col_.data(), colors.data(), n * sizeof(Rgba)) != 0;
  }
  glBindBuffer(GL_ARRAY_BUFFER, inst_pos_vbo_);
  glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(n * 2 * sizeof(float)),
                  inst_pos_.data());
  if (colours_changed) {
    glBindBuffer(GL_ARRAY_BUFFER, inst_col_vbo_);
    glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(n * sizeof(Rgba)), colors.data());
    inst_col_ = colors;
  }
  if (last_agents_sprites_) {
    glUseProgram(point_prog_);
    glUniformMatrix4fv(point_mvp_loc_, 1, GL_FALSE, mvp_);
    glUniform1f(point_px_loc_, r_px);
    glBindVertexArray(point_vao_);
    glDrawArrays(GL_POINTS, 0, static_cast<GLsizei>(n));
  } else {
    glBindBuffer(GL_ARRAY_BUFFER, inst_head_vbo_);
    glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(n * 2 * sizeof(float)),
                    inst_head_.data());
    glUseProgram(agent_prog_);
    glUniformMatrix4fv(agent_mvp_loc_, 1, GL_FALSE, mvp_);
    glUniform1f(agent_radius_loc_, static_cast<float>(radius_m));
    glUniform1f(agent_px_loc_, r_px);
    glBindVertexArray(agent_vao_);
    glDrawArraysInstanced(GL_TRIANGLES, 0, 6, static_cast<GLsizei>(n));
  }
  ++draw_calls_;
  glBindVertexArray(0);
}

}  // namespace game
