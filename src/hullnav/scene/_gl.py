"""The OpenGL side of :func:`hullnav.scene.render`: a headless moderngl context, shaders, buffers.

One EGL context per process and thread (moderngl ``create_standalone_context(backend="egl")``:
Mesa's llvmpipe on a machine without a GPU, the GPU's driver where there is one); a forked
child makes its own. Per target, its vertex buffer is kept while the target lives.
"""

from __future__ import annotations

import os
import threading
import weakref

import numpy as np

_LOCAL = threading.local()
_STATE = {"made": False, "forked_after": False}


def _after_fork_in_child() -> None:
    if _STATE["made"]:
        _STATE["forked_after"] = True


os.register_at_fork(after_in_child=_after_fork_in_child)


class RenderUnavailableError(RuntimeError):
    """No headless OpenGL 3.3 context could be made (moderngl missing, or no EGL/Mesa libraries)."""


_HELP = (
    "pip install 'hullnav[render]' (moderngl) and, on Debian/Ubuntu, apt-get install libegl1 libgl1-mesa-dri "
    "libgles2 (Mesa's EGL and llvmpipe; docs/scene.md)"
)


def _moderngl():
    try:
        import moderngl
    except ImportError as exc:
        raise RenderUnavailableError(f"rendering needs moderngl: {_HELP}") from exc
    return moderngl


def context():
    """The calling thread's :class:`_Renderer` (made on first use)."""
    r = getattr(_LOCAL, "renderer", None)
    if r is not None and r.pid == os.getpid():
        return r
    if _STATE["forked_after"]:
        # Mesa's rendering threads (llvmpipe) and a GPU driver's state do not survive fork(): a
        # context made in the child would hang on its first draw
        raise RenderUnavailableError(
            "this process was forked from one that had rendered: OpenGL cannot be used after fork(). "
            "Start worker processes with the 'spawn' or 'forkserver' method "
            "(multiprocessing.get_context('spawn')), or render only in the workers"
        )
    r = _Renderer()
    _STATE["made"] = True
    _LOCAL.renderer = r
    return r


VERT = """
#version 330
uniform mat3 R;
uniform vec3 t;
uniform vec4 intr;      // fx, fy, cx + 0.5, cy + 0.5 of the pinhole render (GL window pixels)
uniform vec2 size;      // render size W', H'
uniform vec2 nf;        // near, far (m)
in vec3 in_pos;
in vec3 in_nrm;
in vec3 in_mat;
out vec3 v_pc;
out vec3 v_nc;
out vec3 v_pt;
out vec3 v_nt;
out vec3 v_mat;
void main() {
    vec3 pc = R * in_pos + t;
    v_pc = pc; v_nc = R * in_nrm; v_pt = in_pos; v_nt = in_nrm; v_mat = in_mat;
    float z = pc.z;
    float n = nf.x, f = nf.y;
    gl_Position = vec4((2.0 * intr.x / size.x) * pc.x + (2.0 * intr.z / size.x - 1.0) * z,
                       (2.0 * intr.y / size.y) * pc.y + (2.0 * intr.w / size.y - 1.0) * z,
                       z * (f + n) / (f - n) - 2.0 * f * n / (f - n),
                       z);
}
"""

FRAG = """
#version 330
uniform vec3 sun;           // towards the Sun, camera frame (unit)
uniform float ambient;
uniform float gain;         // DN of a white Lambertian face lit head-on
uniform int has_sun;
uniform sampler2DShadow shadow_map;
uniform mat4 light;         // target frame -> shadow-map [0, 1]^3
uniform float offset;       // normal offset of the shadow lookup (m)
uniform float bias;         // depth bias (shadow-map depth units)
in vec3 v_pc;
in vec3 v_nc;
in vec3 v_pt;
in vec3 v_nt;
in vec3 v_mat;
layout(location = 0) out float o_rad;
layout(location = 1) out vec2 o_depth;
void main() {
    vec3 n = normalize(v_nc);
    vec3 nt = normalize(v_nt);
    vec3 v = normalize(-v_pc);
    if (dot(n, v) < 0.0) { n = -n; nt = -nt; }   // two-sided (thin sheets seen from behind)
    float diff = 0.0, spec = 0.0;
    if (has_sun == 1) {
        float ndl = dot(n, sun);
        if (ndl > 0.0) {
            vec4 lc = light * vec4(v_pt + nt * offset, 1.0);
            float vis = texture(shadow_map, vec3(lc.xy, lc.z - bias));
            diff = ndl * vis;
            vec3 h = normalize(sun + v);
            spec = pow(max(dot(n, h), 0.0), v_mat.z) * vis;
        }
    }
    o_rad = gain * (v_mat.x * (ambient + (1.0 - ambient) * diff) + v_mat.y * spec);
    o_depth = vec2(v_pc.z, 1.0);
}
"""

SHADOW_VERT = """
#version 330
uniform mat4 light;
in vec3 in_pos;
void main() {
    vec4 p = light * vec4(in_pos, 1.0);
    gl_Position = vec4(2.0 * p.xyz - 1.0, 1.0);
}
"""

SHADOW_FRAG = """
#version 330
void main() { }
"""

EARTH_VERT = """
#version 330
void main() {
    vec2 p = vec2((gl_VertexID == 1) ? 3.0 : -1.0, (gl_VertexID == 2) ? 3.0 : -1.0);
    gl_Position = vec4(p, 0.0, 1.0);
}
"""

EARTH_FRAG = """
#version 330
uniform vec4 intr;          // fx, fy, cx + 0.5, cy + 0.5 (GL window pixels)
uniform int use_rays;       // 1: the pixel's normalised ray from the rays texture (a distorted camera)
uniform sampler2D rays;
uniform vec3 centre;        // Earth centre, camera frame (m)
uniform float radius;       // Earth radius (m)
uniform vec3 sun;
uniform int has_sun;
uniform float gain;
uniform float albedo;
uniform mat3 spin;          // texture orientation (from the seed)
uniform vec3 shift;         // texture offset (from the seed)
layout(location = 0) out float o_rad;

float hash(vec3 p) {
    p = fract(p * 0.3183099 + vec3(0.71, 0.113, 0.419));
    p *= 17.0;
    return fract(p.x * p.y * p.z * (p.x + p.y + p.z));
}
float vnoise(vec3 x) {
    vec3 i = floor(x);
    vec3 f = fract(x);
    f = f * f * (3.0 - 2.0 * f);
    return mix(mix(mix(hash(i + vec3(0, 0, 0)), hash(i + vec3(1, 0, 0)), f.x),
                   mix(hash(i + vec3(0, 1, 0)), hash(i + vec3(1, 1, 0)), f.x), f.y),
               mix(mix(hash(i + vec3(0, 0, 1)), hash(i + vec3(1, 0, 1)), f.x),
                   mix(hash(i + vec3(0, 1, 1)), hash(i + vec3(1, 1, 1)), f.x), f.y), f.z);
}
float fbm(vec3 p) {
    float a = 0.5, s = 0.0;
    for (int k = 0; k < 6; ++k) { s += a * vnoise(p); p = p * 2.03 + vec3(1.7, 9.2, 3.1); a *= 0.5; }
    return s / 0.984375;
}
void main() {
    vec2 uv = gl_FragCoord.xy;
    vec3 d;
    if (use_rays == 1) {
        d = normalize(vec3(texelFetch(rays, ivec2(uv), 0).rg, 1.0));
    } else {
        d = normalize(vec3((uv.x - intr.z) / intr.x, (uv.y - intr.w) / intr.y, 1.0));
    }
    float b = dot(d, centre);
    float cc = length(centre);
    float c = dot(centre, centre) - radius * radius;
    float disc = b * b - c;
    float rad = 0.0;
    float s_on = (has_sun == 1) ? 1.0 : 0.0;
    // coverage of the pixel by the Earth's disc: the ray's angle inside the limb, in pixels (an
    // antialiased limb at any resolution, not a staircase)
    float theta = acos(clamp(b / cc, -1.0, 1.0));
    float rho = asin(clamp(radius / cc, 0.0, 1.0));
    float cover = clamp(0.5 + (rho - theta) * intr.x, 0.0, 1.0);
    if (cover > 0.0 && b > 0.0) {
        vec3 nrm;
        if (disc > 0.0) {
            float tt = b - sqrt(disc);
            nrm = normalize(tt * d - centre);
        } else {
            nrm = normalize(b * d - centre);  // just off the limb: the tangent point
        }
        vec3 q = spin * nrm;
        float land = smoothstep(0.50, 0.56, fbm(q * 6.0 + shift));
        float cloud = smoothstep(0.42, 0.68, fbm(q * 16.0 + shift.zxy + 11.0));
        float a = mix(mix(0.08, 0.25, land), 0.9, cloud) * albedo / 0.3;
        float mu = max(dot(nrm, sun), 0.0) * s_on;
        float mu0 = max(dot(nrm, -d), 0.0);
        rad = cover * gain * a * mu * (0.6 + 0.4 * mu0);
    }
    // a thin blue-grey limb glow (closest approach of the ray within ~80 km of the surface)
    float h = sqrt(max(dot(centre, centre) - b * b, 0.0)) - radius;
    if (b > 0.0) {
        vec3 pc = b * d - centre;
        float lit = max(dot(normalize(pc), sun) + 0.2, 0.0) * s_on;
        rad += gain * 0.25 * exp(-abs(h) / 25000.0) * lit;
    }
    o_rad = rad;
}
"""


class _Renderer:
    def __init__(self) -> None:
        mgl = _moderngl()
        errors = []
        ctx = None
        for kw in ({"backend": "egl"}, {}):
            try:
                ctx = mgl.create_standalone_context(require=330, **kw)
                break
            except Exception as exc:  # noqa: BLE001 - every backend's failure is reported together
                errors.append(f"{kw.get('backend', 'default')}: {type(exc).__name__}: {exc}")
        if ctx is None:
            raise RenderUnavailableError("no headless OpenGL 3.3 context (" + "; ".join(errors) + f"). {_HELP}")
        self.mgl = mgl
        self.ctx = ctx
        self.pid = os.getpid()
        self.info = dict(ctx.info)
        self.prog = ctx.program(vertex_shader=VERT, fragment_shader=FRAG)
        self.shadow_prog = ctx.program(vertex_shader=SHADOW_VERT, fragment_shader=SHADOW_FRAG)
        self.earth_prog = ctx.program(vertex_shader=EARTH_VERT, fragment_shader=EARTH_FRAG)
        self.earth_vao = ctx.vertex_array(self.earth_prog, [])
        self._meshes: dict[int, tuple] = {}
        self._fbos: dict[tuple, tuple] = {}
        self._shadow: dict[int, tuple] = {}

    # -- per-target buffers
    def mesh(self, target):
        key = id(target)
        hit = self._meshes.get(key)
        if hit is not None and hit[0]() is target:
            return hit[1], hit[2]
        tri = np.asarray(target.triangles, dtype=np.float32).reshape(-1, 3)
        nrm = np.repeat(np.asarray(target.face_normals, dtype=np.float32), 3, axis=0)
        mat = np.stack([target.albedo, target.specular, target.shininess], axis=1).astype(np.float32)
        mat = np.repeat(mat, 3, axis=0)
        data = np.ascontiguousarray(np.hstack([tri, nrm, mat]), dtype=np.float32)
        vbo = self.ctx.buffer(data.tobytes())
        vao = self.ctx.vertex_array(self.prog, [(vbo, "3f 3f 3f", "in_pos", "in_nrm", "in_mat")])
        svao = self.ctx.vertex_array(self.shadow_prog, [(vbo, "3f 24x", "in_pos")])
        if len(self._meshes) >= 16:  # drop dead or old entries
            for k in list(self._meshes)[:8]:
                self._release(k)
        self._meshes[key] = (weakref.ref(target), vao, svao, vbo)
        weakref.finalize(target, self._release, key)
        return vao, svao

    def _release(self, key):
        hit = self._meshes.pop(key, None)
        if hit is not None:
            for obj in hit[1:]:
                try:
                    obj.release()
                except Exception:  # noqa: BLE001 - a released context: nothing to free
                    pass

    # -- framebuffers
    def framebuffers(self, w: int, h: int, samples: int):
        key = (w, h, samples)
        hit = self._fbos.get(key)
        if hit is not None:
            return hit
        ctx = self.ctx
        if len(self._fbos) >= 8:
            for k in list(self._fbos)[:4]:
                for obj in self._fbos.pop(k):
                    obj.release()
        if samples > 1:
            ms = ctx.framebuffer(
                color_attachments=[
                    ctx.renderbuffer((w, h), 1, samples=samples, dtype="f4"),
                    ctx.renderbuffer((w, h), 2, samples=samples, dtype="f4"),
                ],
                depth_attachment=ctx.depth_renderbuffer((w, h), samples=samples),
            )
            rs = ctx.framebuffer(
                color_attachments=[ctx.renderbuffer((w, h), 1, dtype="f4"), ctx.renderbuffer((w, h), 2, dtype="f4")]
            )
        else:
            ms = ctx.framebuffer(
                color_attachments=[ctx.renderbuffer((w, h), 1, dtype="f4"), ctx.renderbuffer((w, h), 2, dtype="f4")],
                depth_attachment=ctx.depth_renderbuffer((w, h)),
            )
            rs = ms
        self._fbos[key] = (ms, rs)
        return ms, rs

    def earth_fbo(self, w: int, h: int):
        key = ("earth", w, h)
        hit = self._fbos.get(key)
        if hit is None:
            hit = (self.ctx.framebuffer(color_attachments=[self.ctx.renderbuffer((w, h), 1, dtype="f4")]),)
            self._fbos[key] = hit
        return hit[0]

    def rays_texture(self, key, rays: np.ndarray):
        """An RG32F texture of per-pixel normalised rays (cached by camera key)."""
        hit = self._fbos.get(("rays", key))
        if hit is None:
            h, w = rays.shape[:2]
            tex = self.ctx.texture((w, h), 2, np.ascontiguousarray(rays, dtype=np.float32).tobytes(), dtype="f4")
            tex.filter = (self.mgl.NEAREST, self.mgl.NEAREST)
            hit = (tex,)
            self._fbos[("rays", key)] = hit
        return hit[0]

    def shadow_map(self, size: int):
        hit = self._shadow.get(size)
        if hit is not None:
            return hit
        tex = self.ctx.depth_texture((size, size))
        tex.compare_func = "<="
        tex.filter = (self.mgl.LINEAR, self.mgl.LINEAR)
        tex.repeat_x = False
        tex.repeat_y = False
        fbo = self.ctx.framebuffer(depth_attachment=tex)
        self._shadow[size] = (tex, fbo)
        return tex, fbo
