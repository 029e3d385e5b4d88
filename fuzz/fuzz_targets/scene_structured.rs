//! Fuzz target, structure-aware: libFuzzer's bytes decide a scene of every primitive kind,
//! transform, material, light and camera option, with numbers drawn from the extremes
//! (0, ±1e-30, ±1e30, NaN, ±inf, …) or from any bit pattern; it is written as TOML text
//! and goes through the loader and, when accepted, both tracers at 4 × 3 pixels. Each
//! must give finite, non-negative pixels, or a refusal that names the file. (Byte-level
//! fuzzing of the text, `scene_loader`, mostly tests the TOML syntax; this reaches the
//! renderer.)

#![no_main]

use std::fmt::Write;

use libfuzzer_sys::arbitrary::{self, Arbitrary, Unstructured};
use libfuzzer_sys::fuzz_target;
use raypack::sampler::Sampler;

/// A number for the scene: mostly an extreme or ordinary value, sometimes any f32.
#[derive(Debug, Clone, Copy)]
struct Num(f32);

const SPECIAL: [f32; 20] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    0.5,
    2.0,
    1e-30,
    -1e-30,
    1e30,
    -1e30,
    1e-6,
    1e6,
    100.0,
    1e-45,
    f32::MAX,
    f32::MIN_POSITIVE,
    f32::NAN,
    f32::INFINITY,
    f32::NEG_INFINITY,
    1.5,
];

impl<'a> Arbitrary<'a> for Num {
    fn arbitrary(u: &mut Unstructured<'a>) -> arbitrary::Result<Num> {
        Ok(Num(match u.int_in_range(0..=3)? {
            0 => f32::from_bits(u.arbitrary()?),
            1 => u.int_in_range(-8..=8)? as f32 * 0.5,
            _ => SPECIAL[u.choose_index(SPECIAL.len())?],
        }))
    }
}

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let x = self.0;
        if x.is_nan() {
            f.write_str("nan")
        } else if x.is_infinite() {
            f.write_str(if x > 0.0 { "inf" } else { "-inf" })
        } else {
            write!(f, "{x:e}")
        }
    }
}

#[derive(Debug, Arbitrary)]
struct V([Num; 3]);

impl std::fmt::Display for V {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "[{}, {}, {}]", self.0[0], self.0[1], self.0[2])
    }
}

#[derive(Debug, Arbitrary)]
enum Step {
    Scale(V),
    Uniform(Num),
    Rotate { axis: V, degrees: Num },
    Translate(V),
    Matrix([[Num; 4]; 4]),
}

#[derive(Debug, Arbitrary)]
enum Shape {
    Sphere {
        center: V,
        radius: Num,
    },
    Plane {
        normal: V,
        point: V,
    },
    Box {
        center: V,
        size: V,
    },
    Cylinder {
        center: V,
        radius: Num,
        height: Num,
        open: bool,
    },
    Triangle {
        vertices: [V; 3],
    },
    Mesh {
        vertices: Vec<V>,
        faces: Vec<[u8; 3]>,
    },
}

#[derive(Debug, Arbitrary)]
struct Object {
    shape: Shape,
    material: u8,
    transform: Vec<Step>,
}

#[derive(Debug, Arbitrary)]
struct Material {
    diffuse: Option<V>,
    checker: bool,
    specular: Option<V>,
    shininess: Option<Num>,
    reflect: Option<V>,
    transmit: Option<Num>,
    ior: Option<Num>,
    filter: Option<V>,
    fresnel: bool,
    roughness: Option<Num>,
    glossy_samples: Option<u8>,
}

#[derive(Debug, Arbitrary)]
struct Scene {
    width: u8,
    height: u8,
    max_depth: u8,
    sampler: u8,
    bailout: Option<Num>,
    ambient: Option<Num>,
    orthographic: bool,
    position: V,
    look_at: V,
    up: Option<V>,
    fov: Option<Num>,
    aperture: Option<Num>,
    lens_samples: Option<u8>,
    lights: Vec<(V, V)>,
    area_light: Option<(V, V, V, u8)>,
    materials: Vec<Material>,
    objects: Vec<Object>,
}

impl Scene {
    fn toml(&self) -> String {
        let mut s = String::new();
        if let Some(a) = self.ambient {
            writeln!(s, "ambient = {a}").unwrap();
        }
        writeln!(
            s,
            "[render]\nwidth = {}\nheight = {}\nmax_depth = {}\nsampler = \"{}\"",
            self.width % 5,
            self.height % 4,
            self.max_depth % 70,
            Sampler::NAMES[self.sampler as usize % Sampler::NAMES.len()]
        )
        .unwrap();
        if let Some(b) = self.bailout {
            writeln!(s, "adc_bailout = {b}").unwrap();
        }
        writeln!(
            s,
            "[camera]\nposition = {}\nlook_at = {}",
            self.position, self.look_at
        )
        .unwrap();
        if self.orthographic {
            writeln!(s, "projection = \"orthographic\"").unwrap();
        }
        if let Some(up) = &self.up {
            writeln!(s, "up = {up}").unwrap();
        }
        if let Some(fov) = self.fov {
            writeln!(
                s,
                "{} = {fov}",
                if self.orthographic {
                    "view_height"
                } else {
                    "fov"
                }
            )
            .unwrap();
        }
        if let Some(a) = self.aperture {
            writeln!(s, "aperture = {a}").unwrap();
        }
        if let Some(n) = self.lens_samples {
            writeln!(s, "lens_samples = {}", n % 5).unwrap();
        }
        for (position, color) in self.lights.iter().take(3) {
            writeln!(s, "[[light]]\nposition = {position}\ncolor = {color}").unwrap();
        }
        if let Some((center, u, v, n)) = &self.area_light {
            writeln!(
                s,
                "[[area_light]]\ncenter = {center}\nu = {u}\nv = {v}\nsamples = {}",
                n % 66
            )
            .unwrap();
        }
        writeln!(
            s,
            "[texture.t]\nchecker = {{ size = 1.0, a = [1, 1, 1], b = [0, 0, 0] }}"
        )
        .unwrap();
        let materials = self.materials.len().min(3);
        for (i, m) in self.materials.iter().take(3).enumerate() {
            writeln!(s, "[material.m{i}]").unwrap();
            let mut key = |k: &str, v: Option<String>| {
                if let Some(v) = v {
                    writeln!(s, "{k} = {v}").unwrap();
                }
            };
            key("diffuse", m.diffuse.as_ref().map(V::to_string));
            key("texture", m.checker.then(|| "\"t\"".to_string()));
            key("specular", m.specular.as_ref().map(V::to_string));
            key("shininess", m.shininess.map(|x| x.to_string()));
            key("reflect", m.reflect.as_ref().map(V::to_string));
            key("transmit", m.transmit.map(|x| x.to_string()));
            key("ior", m.ior.map(|x| x.to_string()));
            key("filter", m.filter.as_ref().map(V::to_string));
            key("fresnel", Some(m.fresnel.to_string()));
            key("roughness", m.roughness.map(|x| x.to_string()));
            key(
                "glossy_samples",
                m.glossy_samples.map(|n| (n % 9).to_string()),
            );
        }
        for o in self.objects.iter().take(8) {
            match &o.shape {
                Shape::Sphere { center, radius } => {
                    writeln!(s, "[[sphere]]\ncenter = {center}\nradius = {radius}").unwrap()
                }
                Shape::Plane { normal, point } => {
                    writeln!(s, "[[plane]]\nnormal = {normal}\npoint = {point}").unwrap()
                }
                Shape::Box { center, size } => {
                    writeln!(s, "[[box]]\ncenter = {center}\nsize = {size}").unwrap()
                }
                Shape::Cylinder { center, radius, height, open } => writeln!(
                    s,
                    "[[cylinder]]\ncenter = {center}\nradius = {radius}\nheight = {height}\nopen = {open}"
                )
                .unwrap(),
                Shape::Triangle { vertices: [a, b, c] } => {
                    writeln!(s, "[[triangle]]\nvertices = [{a}, {b}, {c}]").unwrap()
                }
                Shape::Mesh { vertices, faces } => {
                    let v: Vec<String> = vertices.iter().take(8).map(V::to_string).collect();
                    let f: Vec<String> = faces
                        .iter()
                        .take(8)
                        .map(|[a, b, c]| format!("[{}, {}, {}]", a % 9, b % 9, c % 9))
                        .collect();
                    writeln!(
                        s,
                        "[[mesh]]\nvertices = [{}]\nfaces = [{}]",
                        v.join(", "),
                        f.join(", ")
                    )
                    .unwrap()
                }
            }
            if materials > 0 {
                writeln!(s, "material = \"m{}\"", o.material as usize % materials).unwrap();
            }
            if !o.transform.is_empty() {
                let steps: Vec<String> = o
                    .transform
                    .iter()
                    .take(3)
                    .map(|t| match t {
                        Step::Scale(v) => format!("{{ scale = {v} }}"),
                        Step::Uniform(x) => format!("{{ scale = {x} }}"),
                        Step::Rotate { axis, degrees } => {
                            format!("{{ rotate = {{ axis = {axis}, degrees = {degrees} }} }}")
                        }
                        Step::Translate(v) => format!("{{ translate = {v} }}"),
                        Step::Matrix(m) => {
                            let rows: Vec<String> = m
                                .iter()
                                .map(|r| format!("[{}, {}, {}, {}]", r[0], r[1], r[2], r[3]))
                                .collect();
                            format!("{{ matrix = [{}] }}", rows.join(", "))
                        }
                    })
                    .collect();
                writeln!(s, "transform = [{}]", steps.join(", ")).unwrap();
            }
        }
        s
    }
}

fuzz_target!(|scene: Scene| {
    let text = scene.toml();
    // To turn a crashing input into a scene file for tests/fuzz/.
    if std::env::var_os("RAYPACK_FUZZ_PRINT").is_some() {
        eprintln!("{text}");
    }
    if let Err(e) = raypack_fuzz::check("fuzz.toml", &text, true) {
        panic!("{e} in\n{text}");
    }
});
