//! `--tev`: the image streamed to a tev viewer, checked against a local
//! listener that records and decodes tev's IPC messages (tev's protocol:
//! u32 little-endian packet length including itself, u8 type, then fields;
//! strings NUL-terminated; CreateImage = 4, UpdateImage v3 = 6).

mod support;

use std::io::Read;
use std::net::TcpListener;
use std::thread;

use support::cli::{radcache, repo, stderr, temp_dir};

#[derive(Debug)]
enum Packet {
    Create {
        name: String,
        width: u32,
        height: u32,
        channels: Vec<String>,
    },
    Update {
        name: String,
        channels: Vec<String>,
        x: u32,
        y: u32,
        width: u32,
        height: u32,
        offsets: Vec<u64>,
        strides: Vec<u64>,
        data: Vec<f32>,
    },
}

struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn take(&mut self, n: usize) -> &[u8] {
        let (a, b) = self.0.split_at(n);
        self.0 = b;
        a
    }
    fn u8(&mut self) -> u8 {
        self.take(1)[0]
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take(4).try_into().unwrap())
    }
    fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.take(8).try_into().unwrap())
    }
    fn string(&mut self) -> String {
        let end = self.0.iter().position(|&b| b == 0).expect("NUL-terminated");
        let s = String::from_utf8(self.take(end).to_vec()).unwrap();
        self.take(1);
        s
    }
}

fn decode(stream: &[u8]) -> Vec<Packet> {
    let mut out = Vec::new();
    let mut rest = stream;
    while !rest.is_empty() {
        let len = u32::from_le_bytes(rest[..4].try_into().unwrap()) as usize;
        let mut r = Reader(&rest[4..len]);
        rest = &rest[len..];
        let kind = r.u8();
        out.push(match kind {
            4 => {
                let _focus = r.u8();
                let name = r.string();
                let (width, height) = (r.u32(), r.u32());
                let n = r.u32();
                let channels = (0..n).map(|_| r.string()).collect();
                Packet::Create {
                    name,
                    width,
                    height,
                    channels,
                }
            }
            6 => {
                let _focus = r.u8();
                let name = r.string();
                let n = r.u32() as usize;
                let channels = (0..n).map(|_| r.string()).collect();
                let (x, y, width, height) = (r.u32(), r.u32(), r.u32(), r.u32());
                let offsets = (0..n).map(|_| r.u64()).collect();
                let strides = (0..n).map(|_| r.u64()).collect();
                let data =
                    r.0.chunks_exact(4)
                        .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
                        .collect();
                Packet::Update {
                    name,
                    channels,
                    x,
                    y,
                    width,
                    height,
                    offsets,
                    strides,
                    data,
                }
            }
            k => panic!("packet type {k}: radcache sends CreateImage (4) and UpdateImage (6) only"),
        });
    }
    out
}

/// Render with `--tev` to a listener; returns the decoded packets and the EXR.
fn render_to_listener(name: &str, extra: &[&str]) -> (Vec<Packet>, radcache::image_io::Image) {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let address = listener.local_addr().unwrap().to_string();
    let recorder = thread::spawn(move || {
        let (mut stream, _) = listener.accept().unwrap();
        let mut bytes = Vec::new();
        stream.read_to_end(&mut bytes).unwrap();
        bytes
    });
    let dir = temp_dir(name);
    let exr = dir.join("tev.exr");
    let scene = repo("scenes/cbox_glossy/cbox.gltf");
    let mut args = vec![
        "render",
        &scene,
        "--width",
        "40",
        "--spp",
        "2",
        "-o",
        exr.to_str().unwrap(),
        "--tev",
        &address,
    ];
    args.extend_from_slice(extra);
    let o = radcache(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let packets = decode(&recorder.join().unwrap());
    (packets, radcache::image_io::read_exr(&exr).unwrap())
}

/// The path tracer: one CreateImage of the render's size with R, G, B, then
/// updates that cover every pixel exactly once and carry exactly the pixels
/// the EXR holds (f32 both ways).
#[test]
fn tiles_stream_the_image_the_exr_holds() {
    let (packets, exr) = render_to_listener("tev-path", &["--integrator", "path"]);
    let Packet::Create {
        name,
        width,
        height,
        channels,
    } = &packets[0]
    else {
        panic!("first packet {:?}", packets[0]);
    };
    assert_eq!(name, "tev.exr");
    assert_eq!((*width as usize, *height as usize), (exr.width, exr.height));
    assert_eq!(channels, &["R", "G", "B"]);
    let (w, h) = (exr.width, exr.height);
    let mut seen = vec![0u32; w * h];
    let mut streamed = vec![[f32::NAN; 3]; w * h];
    for p in &packets[1..] {
        let Packet::Update {
            name,
            channels,
            x,
            y,
            width,
            height,
            offsets,
            strides,
            data,
        } = p
        else {
            panic!("unexpected packet {p:?}");
        };
        assert_eq!(name, "tev.exr");
        assert_eq!(channels, &["R", "G", "B"]);
        assert_eq!(
            (offsets.as_slice(), strides.as_slice()),
            (&[0, 1, 2][..], &[3, 3, 3][..])
        );
        assert_eq!(data.len(), 3 * (*width * *height) as usize);
        for j in 0..*height as usize {
            for i in 0..*width as usize {
                let (px, py) = (*x as usize + i, *y as usize + j);
                let k = 3 * (j * *width as usize + i);
                seen[py * w + px] += 1;
                streamed[py * w + px] = [data[k], data[k + 1], data[k + 2]];
            }
        }
    }
    assert!(seen.iter().all(|&n| n == 1), "every pixel exactly once");
    for (k, p) in exr.pixels.iter().enumerate() {
        assert_eq!(streamed[k], p.to_array(), "pixel {k}");
    }
}

/// A cache integrator adds the record view as a second channel group.
#[test]
fn caches_add_the_record_overlay_group() {
    let (packets, _) = render_to_listener("tev-cache", &["--integrator", "radiance-cache"]);
    let Packet::Create { channels, .. } = &packets[0] else {
        panic!("first packet {:?}", packets[0]);
    };
    assert_eq!(
        channels,
        &["R", "G", "B", "records.R", "records.G", "records.B"]
    );
    let overlay: Vec<_> = packets
        .iter()
        .filter(|p| matches!(p, Packet::Update { channels, .. } if channels[0] == "records.R"))
        .collect();
    assert_eq!(overlay.len(), 1, "one record view");
    let Packet::Update { data, .. } = overlay[0] else {
        unreachable!()
    };
    assert!(data.iter().any(|&v| v > 0.0) && data.iter().all(|v| (0.0..=1.0).contains(v)));
}

/// No viewer at the address: a one-line usage error before any work.
#[test]
fn no_viewer_is_an_error_up_front() {
    let free = TcpListener::bind("127.0.0.1:0").unwrap();
    let address = free.local_addr().unwrap().to_string();
    drop(free);
    let dir = temp_dir("tev-none");
    let exr = dir.join("x.exr");
    let o = radcache(&[
        "render",
        &repo("scenes/cbox_glossy/cbox.gltf"),
        "-o",
        exr.to_str().unwrap(),
        "--tev",
        &address,
    ]);
    assert!(!o.status.success());
    assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!("--tev {address}")),
        "{}",
        stderr(&o)
    );
    assert!(!exr.exists());
}
