//! The command line the frame-rate examples take: `[PRESET] [--size WxH] [--frames N]`.

/// The preset (or scene file) named, its scene sized to `--size` (default `size`), and
/// `--frames` (default `frames`).
pub fn scene_from_args(
    size: (u32, u32),
    frames: usize,
) -> Result<(String, scene::Scene, usize), String> {
    let mut preset = "interstellar".to_string();
    let ((mut width, mut height), mut frames) = (size, frames);
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--size" => {
                let v = args.next().ok_or("--size WxH")?;
                let (w, h) = v.split_once('x').ok_or("--size WxH")?;
                width = w.parse().map_err(|_| "--size WxH")?;
                height = h.parse().map_err(|_| "--size WxH")?;
            }
            "--frames" => {
                frames = args
                    .next()
                    .and_then(|v| v.parse().ok())
                    .ok_or("--frames N")?
            }
            other => preset = other.to_string(),
        }
    }
    let (mut scene, _) = viewer::load_scene_source(&preset)?;
    scene.image.width = width;
    scene.image.height = height;
    Ok((preset, scene, frames))
}
