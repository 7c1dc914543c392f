//! Output: rendering a [`Figure`] to PNG bytes or SVG text and writing it to a file.

use super::*;

/// Render `fig` and write it to `path` as a PNG (whatever the file extension).
pub fn write_png(fig: &Figure, path: &Path) -> Result<(), PlotError> {
    let bytes = render_png(fig)?;
    std::fs::write(path, bytes).map_err(|source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Render `fig` and write it to `path` as an SVG document of the same pixel size.
pub fn write_svg(fig: &Figure, path: &Path) -> Result<(), PlotError> {
    let text = render_svg(fig)?;
    std::fs::write(path, text).map_err(|source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Render `fig` to the bytes of an 8-bit RGB PNG file.
pub fn render_png(fig: &Figure) -> Result<Vec<u8>, PlotError> {
    check_figure(fig)?;
    let plan = plan_figure(fig)?;
    let (w, h) = (fig.width, fig.height);
    // Draw at twice the size and average 2x2 blocks: plotters' bitmap lines are not
    // anti-aliased, the downsampling smooths them (and keeps thin steep lines full width).
    let ss: u32 = if w as u64 * h as u64 <= 16_000_000 {
        2
    } else {
        1
    };
    let (bw, bh) = (w * ss, h * ss);
    let mut big = vec![0u8; bw as usize * bh as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut big, (bw, bh)).into_drawing_area();
        draw_figure(&root, fig, &plan, (bw, bh))?;
        root.present().map_err(draw_err)?;
    }
    let buf = if ss == 1 {
        big
    } else {
        downsample2(&big, w as usize, h as usize)
    };
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc
            .write_header()
            .map_err(|e| PlotError::Draw(format!("PNG encoding: {e}")))?;
        writer
            .write_image_data(&buf)
            .map_err(|e| PlotError::Draw(format!("PNG encoding: {e}")))?;
    }
    Ok(out)
}

/// Average 2x2 pixel blocks of an RGB image of size `2w` x `2h`.
pub(crate) fn downsample2(big: &[u8], w: usize, h: usize) -> Vec<u8> {
    let bw = 2 * w;
    let mut out = vec![0u8; w * h * 3];
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                let at = |yy: usize, xx: usize| big[(yy * bw + xx) * 3 + c] as u32;
                let sum = at(2 * y, 2 * x)
                    + at(2 * y, 2 * x + 1)
                    + at(2 * y + 1, 2 * x)
                    + at(2 * y + 1, 2 * x + 1);
                out[(y * w + x) * 3 + c] = ((sum + 2) / 4) as u8;
            }
        }
    }
    out
}

/// Render `fig` to the text of an SVG document.
pub fn render_svg(fig: &Figure) -> Result<String, PlotError> {
    check_figure(fig)?;
    let plan = plan_figure(fig)?;
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, (fig.width, fig.height)).into_drawing_area();
        draw_figure(&root, fig, &plan, (fig.width, fig.height))?;
        root.present().map_err(draw_err)?;
    }
    Ok(text)
}

pub(crate) fn check_figure(fig: &Figure) -> Result<(), PlotError> {
    if fig.panels.is_empty() {
        return Err(PlotError::NoPanels);
    }
    let ok = |s: u32| (MIN_SIDE..=MAX_SIDE).contains(&s);
    if !ok(fig.width) || !ok(fig.height) {
        return Err(PlotError::BadSize {
            width: fig.width,
            height: fig.height,
        });
    }
    register_font()
}

/// Register the embedded DejaVu Sans with plotters, once per process.
pub(crate) fn register_font() -> Result<(), PlotError> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}
