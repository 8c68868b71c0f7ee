//! The images a check compares: RGBA8 buffers (owned or borrowed) and PNG decoding.

use super::CheckError;

/// A borrowed RGBA8 image: `width × height` pixels, row-major from the top-left, four
/// bytes a pixel (R, G, B, A; straight alpha, 0–255), no padding between rows.
///
/// strider's frames are opaque, so a tiny-skia pixmap's premultiplied bytes are the same
/// as straight RGBA ([`ImageRef::from_pixmap`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ImageRef<'a> {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// `width * height * 4` bytes.
    pub rgba: &'a [u8],
}

impl<'a> ImageRef<'a> {
    /// Wraps `rgba`, checking that it holds `width * height` pixels.
    pub fn new(width: u32, height: u32, rgba: &'a [u8]) -> Result<ImageRef<'a>, CheckError> {
        let want = width as usize * height as usize * 4;
        if rgba.len() != want {
            return Err(CheckError::BadBuffer {
                width,
                height,
                len: rgba.len(),
            });
        }
        Ok(ImageRef {
            width,
            height,
            rgba,
        })
    }

    /// Borrows a rendered frame (opaque, so its premultiplied bytes are straight RGBA).
    pub fn from_pixmap(pixmap: &'a tiny_skia::Pixmap) -> ImageRef<'a> {
        ImageRef {
            width: pixmap.width(),
            height: pixmap.height(),
            rgba: pixmap.data(),
        }
    }

    /// The four bytes of pixel (`x`, `y`); the caller keeps `x < width`, `y < height`.
    #[inline]
    pub(crate) fn px(&self, x: u32, y: u32) -> [u8; 4] {
        let i = (y as usize * self.width as usize + x as usize) * 4;
        [
            self.rgba[i],
            self.rgba[i + 1],
            self.rgba[i + 2],
            self.rgba[i + 3],
        ]
    }

    /// Width and height, pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }
}

/// An owned RGBA8 image (the layout of [`ImageRef`]): a decoded reference, a diff image.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// `width * height * 4` bytes, RGBA, straight alpha.
    pub rgba: Vec<u8>,
}

impl Image {
    /// A `width × height` image filled with one RGBA colour.
    pub fn filled(width: u32, height: u32, rgba: [u8; 4]) -> Image {
        let n = width as usize * height as usize;
        Image {
            width,
            height,
            rgba: rgba.repeat(n),
        }
    }

    /// Borrows it.
    pub fn view(&self) -> ImageRef<'_> {
        ImageRef {
            width: self.width,
            height: self.height,
            rgba: &self.rgba,
        }
    }

    /// Sets pixel (`x`, `y`); the caller keeps it inside the image.
    #[inline]
    pub(crate) fn put(&mut self, x: u32, y: u32, p: [u8; 4]) {
        let i = (y as usize * self.width as usize + x as usize) * 4;
        self.rgba[i..i + 4].copy_from_slice(&p);
    }

    /// Encodes it as a PNG (RGBA8, the encoder strider's frames use), appending to `out`
    /// after clearing it.
    pub fn encode_png(&self, out: &mut Vec<u8>) -> Result<(), CheckError> {
        let frame = crate::encode::Frame::new(self.width, self.height, &self.rgba)?;
        crate::encode::encode_png(&frame, out)?;
        Ok(())
    }
}

/// The most bytes a decoded reference may take (a 16384 × 16384 RGBA8 image).
const DECODE_LIMIT: usize = 16384 * 16384 * 4;

/// Decodes a PNG of any colour type and bit depth to RGBA8 (grey expanded to RGB, a
/// missing alpha made 255, 16-bit channels cut to their high byte); the first frame of an
/// APNG. [`CheckError::Decode`] says why a file is not one.
pub fn decode_png(bytes: &[u8]) -> Result<Image, CheckError> {
    let bad = |e: &dyn std::fmt::Display| CheckError::Decode(e.to_string());
    let mut decoder = ::png::Decoder::new_with_limits(
        std::io::Cursor::new(bytes),
        ::png::Limits {
            bytes: DECODE_LIMIT,
        },
    );
    decoder.set_transformations(::png::Transformations::normalize_to_color8());
    let mut reader = decoder.read_info().map_err(|e| bad(&e))?;
    // The png crate's limits bound its own buffers, not the frame the caller allocates:
    // a 64-byte header may declare 64 × 16 777 264 pixels (4 GiB). Checked before any
    // allocation.
    let (w, h) = (reader.info().width, reader.info().height);
    let too_large = || {
        CheckError::Decode(format!(
            "the image is {w}×{h} pixels; a reference image may have at most {} pixels",
            DECODE_LIMIT / 4
        ))
    };
    let size = reader.output_buffer_size().ok_or_else(too_large)?;
    if size > DECODE_LIMIT || u64::from(w) * u64::from(h) * 4 > DECODE_LIMIT as u64 {
        return Err(too_large());
    }
    let mut buf = vec![0u8; size];
    let info = reader.next_frame(&mut buf).map_err(|e| bad(&e))?;
    let (w, h) = (info.width, info.height);
    let n = w as usize * h as usize;
    let (color, _) = reader.output_color_type();
    let line = info.line_size;
    let channels = match color {
        ::png::ColorType::Grayscale => 1,
        ::png::ColorType::GrayscaleAlpha => 2,
        ::png::ColorType::Rgb => 3,
        ::png::ColorType::Rgba => 4,
        ::png::ColorType::Indexed => {
            return Err(CheckError::Decode(
                "an indexed PNG that did not expand".into(),
            ))
        }
    };
    let mut rgba = Vec::with_capacity(n * 4);
    for y in 0..h as usize {
        let row = buf
            .get(y * line..y * line + w as usize * channels)
            .ok_or_else(|| CheckError::Decode("truncated image data".into()))?;
        for p in row.chunks_exact(channels) {
            let px = match channels {
                1 => [p[0], p[0], p[0], 255],
                2 => [p[0], p[0], p[0], p[1]],
                3 => [p[0], p[1], p[2], 255],
                _ => [p[0], p[1], p[2], p[3]],
            };
            rgba.extend_from_slice(&px);
        }
    }
    Ok(Image {
        width: w,
        height: h,
        rgba,
    })
}

/// Width and height from a PNG's header (its first 24 bytes), without decoding it;
/// `None` if `head` does not start like a PNG.
pub fn png_size(head: &[u8]) -> Option<(u32, u32)> {
    if head.len() < 24 || &head[..8] != b"\x89PNG\r\n\x1a\n" || &head[12..16] != b"IHDR" {
        return None;
    }
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    Some((be(&head[16..20]), be(&head[20..24])))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Found by `cargo fuzz run png` (an out-of-memory: a 4 GiB frame allocated for a
    /// 64 × 16 777 264 header): refused from the header, before any allocation.
    #[test]
    fn a_header_larger_than_the_limit_is_refused_before_allocating() {
        let bytes =
            include_bytes!("../../tests/data/fuzz-regressions/png/header-64x16777264-4gib.png");
        assert_eq!(png_size(bytes), Some((64, 16_777_264)));
        let e = decode_png(bytes).unwrap_err().to_string();
        assert!(
            e.contains("64×16777264 pixels; a reference image may have at most"),
            "{e}"
        );
    }

    #[test]
    fn pngs_decode_to_rgba8_whatever_their_colour_type() {
        let mut img = Image::filled(3, 2, [10, 20, 30, 255]);
        img.put(2, 1, [200, 100, 50, 255]);
        let mut bytes = Vec::new();
        img.encode_png(&mut bytes).unwrap();
        assert_eq!(png_size(&bytes), Some((3, 2)));
        assert_eq!(decode_png(&bytes).unwrap(), img);
        // Grey, 16 bits: expanded, cut to the high byte, opaque.
        let mut grey = Vec::new();
        {
            let mut e = ::png::Encoder::new(&mut grey, 2, 1);
            e.set_color(::png::ColorType::Grayscale);
            e.set_depth(::png::BitDepth::Sixteen);
            let mut w = e.write_header().unwrap();
            w.write_image_data(&[0x12, 0x34, 0xff, 0x00]).unwrap();
        }
        let d = decode_png(&grey).unwrap();
        assert_eq!(d.rgba, [0x12, 0x12, 0x12, 255, 0xff, 0xff, 0xff, 255]);
        let e = decode_png(b"not a png").unwrap_err();
        assert!(e.to_string().starts_with("not a PNG image"), "{e}");
        assert_eq!(png_size(b"not a png"), None);
    }
}
