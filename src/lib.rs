//! raypack: a Whitted ray tracer built as a performance laboratory, after a ray-tracing
//! thesis (SPEC.md). The modules, in the order data flows through them:
//!
//! | stage | module | what it does |
//! |---|---|---|
//! | scene file → model | [`scene`] | TOML format, validation with file:line:col, the model |
//! | maths | [`math`] | vectors, rays, 4×4 transforms, counter-based RNG |
//! | primitives | [`geometry`] | sphere, plane, box, cylinder, triangle: intersect, surface |
//! | camera, sampling | [`camera`], [`sampler`] | primary rays, pixel sample patterns |
//! | lights, surfaces | [`light`], [`shading`], [`texture`], [`background`] | SPEC.md §2: lights, materials, bump maps, image maps, probes |
//! | shading step | [`whitted`] | what a hit contributes and spawns, shared by both tracers |
//! | tracing | [`reference`](mod@reference) | the scalar reference tracer (recursive, one ray at a time) |
//! | SoA buffers | [`soa`] | primitives as structure-of-arrays, packet traversal |
//! | passes | [`packet`] | the packet tracer: camera → intersect → shade → occlude, over queues |
//! | frame | [`render`], [`framebuffer`] | tiles in parallel into a linear float framebuffer |
//! | limits | [`budget`] | the memory a render will need, estimated and refused past a limit |
//! | image file | [`output`] | PNG / HDR / EXR, tone mapping, atomic writes |
//! | numbers | [`stats`], [`clock`] | ray counts and timings for `--stats`; the passes' cheap clock |
//! | tools | [`probe`], [`figures`], [`report`] | the analytic sky of `raypack probe`; sampler figures; the benchmark report |

// With `math::Vec3 = V3<f32>` the conversions between the two are the identity.
#![cfg_attr(feature = "vector-unrolled", allow(clippy::useless_conversion))]

pub mod background;
pub mod budget;
pub mod camera;
pub mod clock;
pub mod figures;
pub mod framebuffer;
pub mod geometry;
pub mod light;
pub mod math;
pub mod output;
pub mod packet;
pub mod probe;
pub mod reference;
pub mod render;
pub mod report;
pub mod sampler;
pub mod scene;
pub mod shading;
pub mod soa;
pub mod stats;
pub mod texture;
pub mod whitted;
