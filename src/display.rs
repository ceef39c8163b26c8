//! Progressive display in the tev image viewer (`--tev [HOST:PORT]`, pbrt-v4's
//! `--display-server` convention), over tev's TCP protocol by the `tev_client`
//! crate.
//!
//! The render command connects before loading the scene (a viewer that is not
//! running is an error up front), then per image: [`begin`] creates it in tev
//! (channels R, G, B, and for a cache integrator the record overlay's group
//! `records.R`, `records.G`, `records.B`), every finished tile of
//! [`crate::render::render`] is sent by [`tile`] as it completes (whatever the
//! integrator: its final pass runs through that loop), and the cache's record
//! view follows at the end ([`overlay`]).
//!
//! The connection is process-wide (as pbrt-v4's display server): the render
//! loop needs no extra parameter, and with no connection [`tile`] costs one
//! relaxed atomic load per tile. A send that fails (the viewer closed) prints
//! one warning and ends the display; the render goes on. Display never
//! changes a pixel: it reads finished tiles only.

use std::net::{TcpStream, ToSocketAddrs};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::Duration;

use tev_client::{PacketCreateImage, PacketUpdateImage, TevClient};

use crate::color::{srgb_to_linear, Rgb};

/// tev's default IPC address.
pub const DEFAULT_ADDRESS: &str = "127.0.0.1:14158";

/// Connection attempts give up after this long (a viewer on another machine
/// that does not answer).
const CONNECT_TIMEOUT: Duration = Duration::from_secs(3);

const RGB: [&str; 3] = ["R", "G", "B"];
const RECORDS: [&str; 3] = ["records.R", "records.G", "records.B"];

struct Connection {
    client: TevClient,
    address: String,
    /// The image being shown: its tev name, width and height.
    image: Option<(String, u32, u32)>,
}

static ACTIVE: AtomicBool = AtomicBool::new(false);
static CONNECTION: Mutex<Option<Connection>> = Mutex::new(None);

/// Connect to a running tev at `address` (`HOST:PORT`).
pub fn connect(address: &str) -> Result<(), String> {
    let fail = |e: String| format!("--tev {address}: {e} (is tev running? start it first)");
    let addrs: Vec<_> = address
        .to_socket_addrs()
        .map_err(|e| fail(e.to_string()))?
        .collect();
    let mut last = String::from("no address");
    for a in addrs {
        match TcpStream::connect_timeout(&a, CONNECT_TIMEOUT) {
            Ok(stream) => {
                let _ = stream.set_nodelay(true);
                *lock() = Some(Connection {
                    client: TevClient::wrap(stream),
                    address: address.to_string(),
                    image: None,
                });
                ACTIVE.store(true, Ordering::Release);
                return Ok(());
            }
            Err(e) => last = e.to_string(),
        }
    }
    Err(fail(last))
}

fn lock() -> std::sync::MutexGuard<'static, Option<Connection>> {
    // A panic while holding the lock cannot leave the connection half-written
    // in a way later sends could not survive: keep using it.
    CONNECTION.lock().unwrap_or_else(|e| e.into_inner())
}

/// Whether a viewer is connected.
#[inline]
pub fn active() -> bool {
    ACTIVE.load(Ordering::Relaxed)
}

/// Run `send` on the connection; on failure warn once and disconnect.
fn with_connection(send: impl FnOnce(&mut Connection) -> std::io::Result<()>) {
    if !active() {
        return;
    }
    let mut guard = lock();
    let Some(c) = guard.as_mut() else {
        return;
    };
    if let Err(e) = send(c) {
        eprintln!(
            "warning: --tev {}: {e}; the render goes on without display",
            c.address
        );
        ACTIVE.store(false, Ordering::Release);
        *guard = None;
    }
}

/// Create image `name` (`width` × `height`) in the viewer, with the record
/// overlay's channel group when `records` is set, and make it the target of
/// [`tile`] and [`overlay`].
pub fn begin(name: &str, width: usize, height: usize, records: bool) {
    let name: String = name.chars().filter(|&c| c != '\0').collect();
    with_connection(|c| {
        let channels: Vec<&str> = if records {
            RGB.iter().chain(RECORDS.iter()).copied().collect()
        } else {
            RGB.to_vec()
        };
        c.client.send(PacketCreateImage {
            image_name: &name,
            grab_focus: true,
            width: width as u32,
            height: height as u32,
            channel_names: &channels,
        })?;
        c.image = Some((name, width as u32, height as u32));
        Ok(())
    });
}

/// Send pixels `rgb` (row-major, `w` × `h`) of channel group `channels` at
/// full-image position (`x`, `y`) of the current image.
fn update(channels: &[&str; 3], x: usize, y: usize, w: usize, h: usize, rgb: &[f32]) {
    if w == 0 || h == 0 || rgb.len() != 3 * w * h {
        return;
    }
    with_connection(|c| {
        let Some((name, width, height)) = &c.image else {
            return Ok(());
        };
        if x + w > *width as usize || y + h > *height as usize {
            return Ok(());
        }
        c.client.send(PacketUpdateImage {
            image_name: name,
            grab_focus: false,
            channel_names: channels,
            channel_offsets: &[0, 1, 2],
            channel_strides: &[3, 3, 3],
            x: x as u32,
            y: y as u32,
            width: w as u32,
            height: h as u32,
            data: rgb,
        })
    });
}

/// A finished tile of the current image: `pixels` row-major, `w` × `h`, at
/// full-image position (`x`, `y`).
pub fn tile(x: usize, y: usize, w: usize, h: usize, pixels: &[Rgb]) {
    if !active() {
        return;
    }
    let rgb: Vec<f32> = pixels.iter().flat_map(|p| p.to_array()).collect();
    update(&RGB, x, y, w, h, &rgb);
}

/// The record view (8-bit sRGB rows, `w` × `h`, at (`x`, `y`)) as the
/// `records` channel group, in linear values as tev expects.
pub fn overlay(x: usize, y: usize, w: usize, h: usize, srgb8: &[u8]) {
    if !active() {
        return;
    }
    let rgb: Vec<f32> = srgb8
        .iter()
        .map(|&v| srgb_to_linear(f32::from(v) / 255.0))
        .collect();
    update(&RECORDS, x, y, w, h, &rgb);
}
