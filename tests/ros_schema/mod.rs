//! A serde serializer that records the shape of a value (field names, order
//! and primitive types) instead of bytes, so a Rust type can be compared with
//! an interface file. Sequences take the shape of their first element, so
//! samples must hold one element in every sequence.

use serde::ser::{self, Serialize};

/// The recorded shape of a value.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    Bool,
    U8,
    U32,
    I32,
    U64,
    F64,
    Str,
    /// A sequence; `Unknown` element when the sample was empty.
    Seq(Box<Shape>),
    Struct(Vec<(String, Shape)>),
    /// Anything the interfaces do not use.
    Other(&'static str),
    Unknown,
}

pub fn shape_of<T: Serialize>(v: &T) -> Shape {
    v.serialize(Recorder).expect("recording never fails")
}

#[derive(Debug)]
pub struct Error(String);
impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for Error {}
impl ser::Error for Error {
    fn custom<T: std::fmt::Display>(msg: T) -> Self {
        Error(msg.to_string())
    }
}

struct Recorder;

pub struct SeqRec(Option<Shape>);
pub struct StructRec(Vec<(String, Shape)>);

impl ser::SerializeSeq for SeqRec {
    type Ok = Shape;
    type Error = Error;
    fn serialize_element<T: ?Sized + Serialize>(&mut self, v: &T) -> Result<(), Error> {
        if self.0.is_none() {
            self.0 = Some(v.serialize(Recorder)?);
        }
        Ok(())
    }
    fn end(self) -> Result<Shape, Error> {
        Ok(Shape::Seq(Box::new(self.0.unwrap_or(Shape::Unknown))))
    }
}

impl ser::SerializeTuple for SeqRec {
    type Ok = Shape;
    type Error = Error;
    fn serialize_element<T: ?Sized + Serialize>(&mut self, v: &T) -> Result<(), Error> {
        ser::SerializeSeq::serialize_element(self, v)
    }
    fn end(self) -> Result<Shape, Error> {
        Ok(Shape::Other("tuple"))
    }
}

impl ser::SerializeStruct for StructRec {
    type Ok = Shape;
    type Error = Error;
    fn serialize_field<T: ?Sized + Serialize>(&mut self, key: &'static str, v: &T) -> Result<(), Error> {
        self.0.push((key.to_owned(), v.serialize(Recorder)?));
        Ok(())
    }
    fn end(self) -> Result<Shape, Error> {
        Ok(Shape::Struct(self.0))
    }
}

macro_rules! other {
    ($($name:ident($($arg:ty),*)),*) => {
        $(fn $name(self, $(_: $arg),*) -> Result<Shape, Error> { Ok(Shape::Other(stringify!($name))) })*
    };
}

impl ser::Serializer for Recorder {
    type Ok = Shape;
    type Error = Error;
    type SerializeSeq = SeqRec;
    type SerializeTuple = SeqRec;
    type SerializeTupleStruct = ser::Impossible<Shape, Error>;
    type SerializeTupleVariant = ser::Impossible<Shape, Error>;
    type SerializeMap = ser::Impossible<Shape, Error>;
    type SerializeStruct = StructRec;
    type SerializeStructVariant = ser::Impossible<Shape, Error>;

    fn serialize_bool(self, _: bool) -> Result<Shape, Error> {
        Ok(Shape::Bool)
    }
    fn serialize_u8(self, _: u8) -> Result<Shape, Error> {
        Ok(Shape::U8)
    }
    fn serialize_u32(self, _: u32) -> Result<Shape, Error> {
        Ok(Shape::U32)
    }
    fn serialize_i32(self, _: i32) -> Result<Shape, Error> {
        Ok(Shape::I32)
    }
    fn serialize_u64(self, _: u64) -> Result<Shape, Error> {
        Ok(Shape::U64)
    }
    fn serialize_f64(self, _: f64) -> Result<Shape, Error> {
        Ok(Shape::F64)
    }
    fn serialize_str(self, _: &str) -> Result<Shape, Error> {
        Ok(Shape::Str)
    }
    other!(
        serialize_i8(i8),
        serialize_i16(i16),
        serialize_i64(i64),
        serialize_u16(u16),
        serialize_f32(f32),
        serialize_char(char),
        serialize_bytes(&[u8]),
        serialize_none(),
        serialize_unit(),
        serialize_unit_struct(&'static str),
        serialize_unit_variant(&'static str, u32, &'static str)
    );
    fn serialize_some<T: ?Sized + Serialize>(self, _: &T) -> Result<Shape, Error> {
        Ok(Shape::Other("option"))
    }
    fn serialize_newtype_struct<T: ?Sized + Serialize>(self, _: &'static str, v: &T) -> Result<Shape, Error> {
        v.serialize(self)
    }
    fn serialize_newtype_variant<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: &T,
    ) -> Result<Shape, Error> {
        Ok(Shape::Other("enum"))
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<SeqRec, Error> {
        Ok(SeqRec(None))
    }
    fn serialize_tuple(self, _: usize) -> Result<SeqRec, Error> {
        Ok(SeqRec(None))
    }
    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Self::SerializeTupleStruct, Error> {
        Err(Error("tuple struct".into()))
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleVariant, Error> {
        Err(Error("enum".into()))
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Self::SerializeMap, Error> {
        Err(Error("map".into()))
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<StructRec, Error> {
        Ok(StructRec(Vec::new()))
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeStructVariant, Error> {
        Err(Error("enum".into()))
    }
}
