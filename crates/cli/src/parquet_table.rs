//! `forcectl sweep ... -o TABLE.parquet`: the sweep's table as one Parquet
//! row group, a column per table column, every column optional (an empty
//! CSV cell is a null). A column of whole numbers only is INT64; one with
//! reals (and whole numbers) DOUBLE; any other (text, or all empty) a UTF-8
//! string, holding the CSV's text. Uncompressed: the parquet crate is built
//! without its codecs.

use std::path::Path;
use std::sync::Arc;

use forcectl::experiment::sweep::{Cell, Table};
use parquet::basic::{LogicalType, Repetition, Type as Physical};
use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;

#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Int,
    Real,
    Text,
}

fn kind(table: &Table, c: usize) -> Kind {
    let cells = || table.rows.iter().map(move |r| &r[c]);
    if cells().all(|x| matches!(x, Cell::Int(_) | Cell::Empty))
        && cells().any(|x| matches!(x, Cell::Int(_)))
    {
        Kind::Int
    } else if cells().all(|x| matches!(x, Cell::Int(_) | Cell::Real(_) | Cell::Empty))
        && cells().any(|x| !matches!(x, Cell::Empty))
    {
        Kind::Real
    } else {
        Kind::Text
    }
}

/// Writes `table` to `path` as Parquet.
pub fn write(table: &Table, path: &Path) -> Result<(), forcectl::Error> {
    let err = |e: parquet::errors::ParquetError| forcectl::Error::Io {
        context: format!("cannot write {}", path.display()),
        source: std::io::Error::other(e.to_string()),
    };
    let kinds: Vec<Kind> = (0..table.columns.len()).map(|c| kind(table, c)).collect();
    let fields = table
        .columns
        .iter()
        .zip(&kinds)
        .map(|(name, k)| {
            let b = match k {
                Kind::Int => Type::primitive_type_builder(name, Physical::INT64),
                Kind::Real => Type::primitive_type_builder(name, Physical::DOUBLE),
                Kind::Text => Type::primitive_type_builder(name, Physical::BYTE_ARRAY)
                    .with_logical_type(Some(LogicalType::String)),
            };
            b.with_repetition(Repetition::OPTIONAL)
                .build()
                .map(Arc::new)
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(err)?;
    let schema = Type::group_type_builder("sweep")
        .with_fields(fields)
        .build()
        .map_err(err)?;
    let file = std::fs::File::create(path).map_err(|e| forcectl::Error::Io {
        context: format!("cannot write {}", path.display()),
        source: e,
    })?;
    let props = WriterProperties::builder()
        .set_created_by(format!("forcectl {}", env!("CARGO_PKG_VERSION")))
        .build();
    let mut w = SerializedFileWriter::new(file, Arc::new(schema), Arc::new(props)).map_err(err)?;
    let mut rg = w.next_row_group().map_err(err)?;
    let mut c = 0;
    while let Some(mut col) = rg.next_column().map_err(err)? {
        let cells: Vec<&Cell> = table.rows.iter().map(|r| &r[c]).collect();
        let def: Vec<i16> = cells
            .iter()
            .map(|x| i16::from(!matches!(x, Cell::Empty)))
            .collect();
        match kinds[c] {
            Kind::Int => {
                let v: Vec<i64> = cells
                    .iter()
                    .filter_map(|x| match x {
                        Cell::Int(i) => Some(*i),
                        _ => None,
                    })
                    .collect();
                col.typed::<Int64Type>().write_batch(&v, Some(&def), None)
            }
            Kind::Real => {
                let v: Vec<f64> = cells
                    .iter()
                    .filter_map(|x| match x {
                        Cell::Int(i) => Some(*i as f64),
                        Cell::Real(x) => Some(*x),
                        _ => None,
                    })
                    .collect();
                col.typed::<DoubleType>().write_batch(&v, Some(&def), None)
            }
            Kind::Text => {
                let v: Vec<ByteArray> = cells
                    .iter()
                    .filter(|x| !matches!(x, Cell::Empty))
                    .map(|x| ByteArray::from(x.text().as_str()))
                    .collect();
                col.typed::<ByteArrayType>()
                    .write_batch(&v, Some(&def), None)
            }
        }
        .map_err(err)?;
        col.close().map_err(err)?;
        c += 1;
    }
    rg.close().map_err(err)?;
    w.close().map_err(err)?;
    Ok(())
}
