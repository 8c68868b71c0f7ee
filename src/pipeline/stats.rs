//! What a render run measured: frames, time per stage, bytes and peak memory.

/// Timings of one run, for the final line and `--stats`.
#[derive(Debug, Clone, Default)]
pub struct Stats {
    /// Frames written.
    pub frames: usize,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Output format (`png`, `apng`, `gif`, `mp4`, `sheet`).
    pub format: &'static str,
    /// Wall-clock time, seconds.
    pub wall: f64,
    /// CPU time spent posing (summed over workers), seconds.
    pub pose: f64,
    /// CPU time spent rasterising, seconds.
    pub raster: f64,
    /// CPU time spent encoding, seconds.
    pub encode: f64,
    /// Time spent writing files (or piping to ffmpeg), seconds.
    pub write: f64,
    /// Bytes of output written.
    pub bytes: u64,
    /// Peak resident memory of the process (`VmHWM`), bytes; 0 where unknown.
    pub peak_memory: u64,
}

impl Stats {
    /// Frames per second, end to end.
    pub fn fps(&self) -> f64 {
        self.frames as f64 / self.wall.max(1e-9)
    }

    /// One line of JSON.
    pub fn to_json(&self) -> String {
        format!(
            "{{\"frames\":{},\"width\":{},\"height\":{},\"format\":\"{}\",\"wall_s\":{:.6},\
             \"frames_per_s\":{:.1},\"pose_s\":{:.6},\"raster_s\":{:.6},\"encode_s\":{:.6},\
             \"write_s\":{:.6},\"bytes\":{},\"peak_memory_bytes\":{},\"threads\":{}}}",
            self.frames,
            self.width,
            self.height,
            self.format,
            self.wall,
            self.fps(),
            self.pose,
            self.raster,
            self.encode,
            self.write,
            self.bytes,
            self.peak_memory,
            rayon::current_num_threads()
        )
    }
}

/// Peak resident set size of this process (`VmHWM` in `/proc/self/status`), bytes.
pub fn peak_memory() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        })
        .map_or(0, |kb| kb * 1024)
}
