//! A three-band float GeoTIFF: RI, point count and cell state.

use crate::cloud::GeoKeys;
use crate::map::{CellKind, MapLayers};
use crate::write::png::WriteError;
use std::io::Cursor;
use tiff::encoder::colortype::ColorType;
use tiff::encoder::TiffEncoder;
use tiff::tags::{PhotometricInterpretation, SampleFormat, Tag};

/// Three f32 samples per pixel, one photometric channel plus two extra samples.
///
/// One image directory with three samples is what GIS tools read as three bands;
/// f32 for all three keeps one sample format (counts are exact in f32 up to 2^24,
/// far beyond any cell's count).
struct ThreeBandF32;

impl ColorType for ThreeBandF32 {
    type Inner = f32;
    const TIFF_VALUE: PhotometricInterpretation = PhotometricInterpretation::BlackIsZero;
    const BITS_PER_SAMPLE: &'static [u16] = &[32, 32, 32];
    const SAMPLE_FORMAT: &'static [SampleFormat] = &[SampleFormat::IEEEFP; 3];
    fn horizontal_predict(row: &[f32], result: &mut Vec<f32>) {
        // Never called: no predictor is configured.
        result.extend_from_slice(row);
    }
}

/// GeoKey ids used below (GeoTIFF 1.1).
const GT_MODEL_TYPE: u16 = 1024;
const GT_RASTER_TYPE: u16 = 1025;
const PROJECTED_CRS: u16 = 3072;
const RASTER_PIXEL_IS_AREA: u16 = 1;
const MODEL_PROJECTED: u16 = 1;
const USER_DEFINED: u16 = 32767;

/// The key directory to write: the input's own keys when it had them (with the
/// raster type forced to PixelIsArea, which is what a cell is), else a projected,
/// user-defined CRS so tools at least place the map in metres.
fn key_directory(keys: Option<&GeoKeys>) -> Vec<u16> {
    let mut entries: Vec<[u16; 4]> = match keys {
        Some(k) if k.directory.len() >= 4 => k.directory[4..]
            .chunks_exact(4)
            .map(|e| [e[0], e[1], e[2], e[3]])
            .collect(),
        _ => vec![
            [GT_MODEL_TYPE, 0, 1, MODEL_PROJECTED],
            [PROJECTED_CRS, 0, 1, USER_DEFINED],
        ],
    };
    entries.retain(|e| e[0] != GT_RASTER_TYPE);
    entries.push([GT_RASTER_TYPE, 0, 1, RASTER_PIXEL_IS_AREA]);
    // Readers binary-search the keys, so they must be sorted by id.
    entries.sort_by_key(|e| e[0]);
    let mut dir = vec![1, 1, 0, entries.len() as u16];
    for e in entries {
        dir.extend_from_slice(&e);
    }
    dir
}

/// Writes the map as a georeferenced TIFF: band 1 RI (NaN where invalid, declared as
/// nodata), band 2 point count, band 3 state (0 empty, 1 too few, 2 valid).
/// Image row 0 is the northern (largest y) edge, as GeoTIFF expects.
pub fn write_geotiff(map: &MapLayers, keys: Option<&GeoKeys>) -> Result<Vec<u8>, WriteError> {
    if map.cols == 0 || map.rows == 0 {
        return Err(WriteError::EmptyMap);
    }
    let (w, h) = (map.cols as usize, map.rows as usize);
    let mut data = Vec::with_capacity(w * h * 3);
    for img_row in 0..map.rows {
        let row = map.rows - 1 - img_row;
        for col in 0..map.cols {
            let c = map.cell(col, row).copied().unwrap_or_default();
            // The band is f32: RI to 7 digits, as a raster needs.
            let ri = if c.kind == CellKind::Valid {
                c.ri as f32
            } else {
                f32::NAN
            };
            data.extend_from_slice(&[ri, c.count as f32, f32::from(c.kind.code())]);
        }
    }
    let tiff_err = |e: tiff::TiffError| WriteError::Encode(format!("GeoTIFF: {e}"));
    let mut out = Cursor::new(Vec::new());
    {
        let mut enc = TiffEncoder::new(&mut out).map_err(tiff_err)?;
        let mut image = enc
            .new_image::<ThreeBandF32>(map.cols, map.rows)
            .map_err(tiff_err)?;
        let top_y = map.corner_m[1] + map.extent_m()[1];
        let d = image.encoder();
        d.write_tag(Tag::ExtraSamples, &[0u16, 0][..])
            .map_err(tiff_err)?;
        d.write_tag(
            Tag::ModelPixelScaleTag,
            &[map.cell_size_m, map.cell_size_m, 0.0][..],
        )
        .map_err(tiff_err)?;
        // Pixel (0, 0)'s outer corner is the map's minimum x and maximum y.
        d.write_tag(
            Tag::ModelTiepointTag,
            &[0.0, 0.0, 0.0, map.corner_m[0], top_y, 0.0][..],
        )
        .map_err(tiff_err)?;
        d.write_tag(Tag::GeoKeyDirectoryTag, &key_directory(keys)[..])
            .map_err(tiff_err)?;
        if let Some(k) = keys {
            if !k.doubles.is_empty() {
                d.write_tag(Tag::GeoDoubleParamsTag, &k.doubles[..])
                    .map_err(tiff_err)?;
            }
            if !k.ascii.is_empty() {
                d.write_tag(Tag::GeoAsciiParamsTag, k.ascii.as_str())
                    .map_err(tiff_err)?;
            }
        }
        d.write_tag(Tag::GdalNodata, "nan").map_err(tiff_err)?;
        // GDAL shows these as band descriptions.
        let meta = "<GDALMetadata><Item name=\"DESCRIPTION\" sample=\"0\" role=\"description\">ri</Item>\
<Item name=\"DESCRIPTION\" sample=\"1\" role=\"description\">count</Item>\
<Item name=\"DESCRIPTION\" sample=\"2\" role=\"description\">state (0 empty, 1 too_few, 2 valid)</Item>\
</GDALMetadata>";
        d.write_tag(Tag::Unknown(42112), meta).map_err(tiff_err)?;
        image.write_data(&data).map_err(tiff_err)?;
    }
    Ok(out.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_sorted_and_raster_type_is_area() {
        let k = GeoKeys {
            directory: vec![1, 1, 0, 2, 3072, 0, 1, 32633, 1024, 0, 1, 1],
            ..GeoKeys::default()
        };
        let d = key_directory(Some(&k));
        assert_eq!(d[..4], [1, 1, 0, 3]);
        let ids: Vec<u16> = d[4..].chunks(4).map(|e| e[0]).collect();
        assert_eq!(ids, [1024, 1025, 3072]);
        assert_eq!(k.epsg(), Some(32633));
    }
}
