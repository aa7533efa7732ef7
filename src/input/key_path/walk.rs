//! The walk of a key path through a value as serde reads it: a deserializer that passes every
//! call on to ron's and keeps the path of the part being read. Setting a key, it reads the part
//! at the key from the new text instead, with the visitor of the part's own type, and refuses a
//! key that names no part on the way there; reading a file, it keeps the path where an error
//! arose.

use super::{KeyPath, KeyPathError, Step};
use serde::Deserialize as _;
use serde::de::{self, DeserializeSeed, Deserializer, EnumAccess, MapAccess, SeqAccess, VariantAccess, Visitor};
use std::cell::{Cell, RefCell};
use std::fmt;

/// Where the part being read is, against the key being set.
enum Place<'de> {
    /// At the key: read the new text, whose value is this.
    Target(&'de str),
    /// On the way to the key, which goes on with this step.
    Along(Step),
    /// Elsewhere, or no key is being set.
    Off,
}

/// The state of one walk, shared by the wrappers at every level.
pub(super) struct Walk<'de> {
    /// The key being set and the RON text of its new value.
    target: Option<(Vec<Step>, &'de str)>,
    /// The path of the part being read.
    path: RefCell<Vec<Step>>,
    /// The path where the first error arose.
    at_error: RefCell<Option<Vec<Step>>>,
    /// Why the key cannot be set, when it cannot.
    refusal: RefCell<Option<KeyPathError>>,
    /// Whether the key's new value has been read.
    reached: Cell<bool>,
    /// The name of the map key read last.
    key: RefCell<Option<String>>,
}

impl<'de> Walk<'de> {
    /// A walk that sets nothing and keeps the path of an error.
    pub(super) fn tracking() -> Self {
        Self {
            target: None,
            path: RefCell::new(Vec::new()),
            at_error: RefCell::new(None),
            refusal: RefCell::new(None),
            reached: Cell::new(false),
            key: RefCell::new(None),
        }
    }

    /// A walk that reads the part at `target` from the RON text `value`.
    pub(super) fn setting(target: Vec<Step>, value: &'de str) -> Self {
        Self {
            target: Some((target, value)),
            ..Self::tracking()
        }
    }

    /// Why the key cannot be set, if it cannot.
    pub(super) fn refusal(&self) -> Option<KeyPathError> {
        self.refusal.borrow_mut().take()
    }

    /// Whether the key's new value was read.
    pub(super) fn reached(&self) -> bool {
        self.reached.get()
    }

    /// The path where the first error arose.
    pub(super) fn path_at_error(&self) -> Option<Vec<Step>> {
        self.at_error.borrow().clone()
    }

    fn place(&self) -> Place<'de> {
        let Some((target, value)) = &self.target else {
            return Place::Off;
        };
        let path = self.path.borrow();
        if *path == *target {
            Place::Target(value)
        } else if target.starts_with(&path) {
            Place::Along(target[path.len()].clone())
        } else {
            Place::Off
        }
    }

    fn here(&self) -> KeyPath {
        KeyPath(self.path.borrow().clone())
    }

    /// Record `refusal` (the first one counts) and give it as an error of the reader.
    fn refuse<E: de::Error>(&self, refusal: KeyPathError) -> E {
        let message = refusal.to_string();
        self.refusal.borrow_mut().get_or_insert(refusal);
        E::custom(message)
    }

    /// Refuse to go on with `below` into a part that is `what`, if the key goes into it.
    fn leaf<E: de::Error>(&self, what: &'static str) -> Result<(), E> {
        match self.place() {
            Place::Along(below) => Err(self.refuse(KeyPathError::NothingInside {
                parent: self.here(),
                what,
                below,
            })),
            _ => Ok(()),
        }
    }

    /// `result`, with the path recorded if it is the first error.
    fn noted<T, E>(&self, result: Result<T, E>) -> Result<T, E> {
        self.noted_at(result, None)
    }

    /// `result`, with the path (and `step` below it, if given) recorded if it is the first error.
    fn noted_at<T, E>(&self, result: Result<T, E>, step: Option<&str>) -> Result<T, E> {
        if result.is_err() {
            self.at_error.borrow_mut().get_or_insert_with(|| {
                let mut path = self.path.borrow().clone();
                path.extend(step.map(|name| Step::Field(name.to_string())));
                path
            });
        }
        result
    }

    /// `read` with `step` on the path.
    fn within<T>(&self, step: Step, read: impl FnOnce() -> T) -> T {
        self.path.borrow_mut().push(step);
        let result = read();
        self.path.borrow_mut().pop();
        result
    }

    /// The new value read from `text` by `read`, which must take all of it.
    fn replace<T, E: de::Error>(
        &self,
        text: &'de str,
        read: impl FnOnce(&mut ron::Deserializer<'de>) -> Result<T, ron::Error>,
    ) -> Result<T, E> {
        let does_not_fit = |reason: String| KeyPathError::DoesNotFit {
            value: text.to_string(),
            reason,
        };
        let mut deserializer = ron::Deserializer::from_str(text).map_err(|e| self.refuse(does_not_fit(e.to_string())))?;
        let value = read(&mut deserializer).map_err(|e| self.refuse(does_not_fit(deserializer.span_error(e).to_string())))?;
        deserializer.end().map_err(|e| {
            self.refuse(KeyPathError::NotOneValue {
                value: text.to_string(),
                reason: deserializer.span_error(e).to_string(),
            })
        })?;
        self.reached.set(true);
        Ok(value)
    }
}

/// A deserializer of one part of the value, at the walk's path.
pub(super) struct At<'w, 'de, D> {
    de: D,
    walk: &'w Walk<'de>,
}

impl<'w, 'de, D: Deserializer<'de>> At<'w, 'de, D> {
    /// The part read by `de`, at the walk's path.
    pub(super) fn new(de: D, walk: &'w Walk<'de>) -> Self {
        Self { de, walk }
    }

    /// Read the part with `read` and `visitor`, or at the key skip it and read the new text with
    /// `replace` instead.
    fn go<V: Visitor<'de>>(
        self,
        visitor: V,
        read: impl FnOnce(D, Track<'w, 'de, V>) -> Result<V::Value, D::Error>,
        replace: impl FnOnce(&mut ron::Deserializer<'de>, V) -> Result<V::Value, ron::Error>,
    ) -> Result<V::Value, D::Error> {
        let walk = self.walk;
        match walk.place() {
            Place::Target(text) => {
                de::IgnoredAny::deserialize(self.de)?;
                walk.replace(text, |de| replace(de, visitor))
            }
            _ => walk.noted(read(self.de, Track { visitor, walk })),
        }
    }
}

/// Every method of `Deserializer` but `deserialize_struct`, each made by
/// `$call!(self, visitor, method(arguments))`.
macro_rules! forwarded_methods {
    ($call:ident) => {
        forwarded_methods! {
            @plain $call: deserialize_any deserialize_bool deserialize_i8 deserialize_i16 deserialize_i32
            deserialize_i64 deserialize_i128 deserialize_u8 deserialize_u16 deserialize_u32 deserialize_u64
            deserialize_u128 deserialize_f32 deserialize_f64 deserialize_char deserialize_str
            deserialize_string deserialize_bytes deserialize_byte_buf deserialize_option deserialize_unit
            deserialize_seq deserialize_map deserialize_identifier deserialize_ignored_any
        }

        fn deserialize_unit_struct<V: Visitor<'de>>(self, name: &'static str, visitor: V) -> Result<V::Value, D::Error> {
            $call!(self, visitor, deserialize_unit_struct(name))
        }

        fn deserialize_newtype_struct<V: Visitor<'de>>(self, name: &'static str, visitor: V) -> Result<V::Value, D::Error> {
            $call!(self, visitor, deserialize_newtype_struct(name))
        }

        fn deserialize_tuple<V: Visitor<'de>>(self, len: usize, visitor: V) -> Result<V::Value, D::Error> {
            $call!(self, visitor, deserialize_tuple(len))
        }

        fn deserialize_tuple_struct<V: Visitor<'de>>(self, name: &'static str, len: usize, visitor: V) -> Result<V::Value, D::Error> {
            $call!(self, visitor, deserialize_tuple_struct(name, len))
        }

        fn deserialize_enum<V: Visitor<'de>>(
            self,
            name: &'static str,
            variants: &'static [&'static str],
            visitor: V,
        ) -> Result<V::Value, D::Error> {
            $call!(self, visitor, deserialize_enum(name, variants))
        }

        fn is_human_readable(&self) -> bool {
            self.de.is_human_readable()
        }
    };
    (@plain $call:ident: $($method:ident)*) => {$(
        fn $method<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, D::Error> {
            $call!(self, visitor, $method())
        }
    )*};
}

/// A call of [`At`]: through [`At::go`], the same method on the outer text and on the new one.
macro_rules! walked {
    ($self:ident, $visitor:ident, $method:ident($($argument:ident),*)) => {
        $self.go($visitor, |de, v| de.$method($($argument,)* v), |de, v| de.$method($($argument,)* v))
    };
}

impl<'w, 'de, D: Deserializer<'de>> Deserializer<'de> for At<'w, 'de, D> {
    type Error = D::Error;

    forwarded_methods!(walked);

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, D::Error> {
        self.walk.has_field(fields)?;
        walked!(self, visitor, deserialize_struct(name, fields))
    }
}

impl Walk<'_> {
    /// Refuse a key that goes on with a field the struct of `fields` does not have.
    fn has_field<E: de::Error>(&self, fields: &'static [&'static str]) -> Result<(), E> {
        match self.place() {
            Place::Along(Step::Field(field)) if !fields.contains(&field.as_str()) => Err(self.refuse(KeyPathError::NoField {
                parent: self.here(),
                field,
                fields: fields.iter().map(|f| f.to_string()).collect(),
            })),
            Place::Along(below @ Step::Index(_)) => Err(self.refuse(KeyPathError::NothingInside {
                parent: self.here(),
                what: "a struct",
                below,
            })),
            _ => Ok(()),
        }
    }
}

/// The visitor of a part, which passes what it reads on to the part's own visitor and keeps the
/// walk going into the part's parts.
struct Track<'w, 'de, V> {
    visitor: V,
    walk: &'w Walk<'de>,
}

/// The visits of a value without parts but text, each made by `$call!(self, method, value,
/// what)`, where `what` names the value in a refusal; `@each` makes those listed.
macro_rules! leaf_visit_methods {
    ($call:ident) => {
        leaf_visit_methods! {
            @each $call:
            visit_bool: bool => "true or false";
            visit_i8: i8 => "a number";
            visit_i16: i16 => "a number";
            visit_i32: i32 => "a number";
            visit_i64: i64 => "a number";
            visit_i128: i128 => "a number";
            visit_u8: u8 => "a number";
            visit_u16: u16 => "a number";
            visit_u32: u32 => "a number";
            visit_u64: u64 => "a number";
            visit_u128: u128 => "a number";
            visit_f32: f32 => "a number";
            visit_f64: f64 => "a number";
            visit_char: char => "a character";
            visit_bytes: &[u8] => "bytes";
            visit_borrowed_bytes: &'de [u8] => "bytes";
            visit_byte_buf: Vec<u8> => "bytes";
        }
    };
    (@each $call:ident: $($method:ident: $t:ty => $what:literal;)*) => {$(
        fn $method<E: de::Error>(self, v: $t) -> Result<V::Value, E> {
            $call!(self, $method, v, $what)
        }
    )*};
}

/// A visit of [`Track`]: refused on the way to a key below it, else passed on.
macro_rules! tracked {
    ($self:ident, $method:ident, $v:ident, $what:literal) => {{
        $self.walk.leaf($what)?;
        $self.visitor.$method($v)
    }};
}

impl<'de, V: Visitor<'de>> Visitor<'de> for Track<'_, 'de, V> {
    type Value = V::Value;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        self.visitor.expecting(f)
    }

    leaf_visit_methods!(tracked);

    leaf_visit_methods! {
        @each tracked:
        visit_str: &str => "text";
        visit_borrowed_str: &'de str => "text";
        visit_string: String => "text";
    }

    fn visit_unit<E: de::Error>(self) -> Result<V::Value, E> {
        self.walk.leaf("`()`")?;
        self.visitor.visit_unit()
    }

    fn visit_none<E: de::Error>(self) -> Result<V::Value, E> {
        if let Place::Along(below) = self.walk.place() {
            return Err(self.walk.refuse(KeyPathError::ThroughNone {
                parent: self.walk.here(),
                below,
            }));
        }
        self.visitor.visit_none()
    }

    fn visit_some<D: Deserializer<'de>>(self, de: D) -> Result<V::Value, D::Error> {
        self.visitor.visit_some(At::new(de, self.walk))
    }

    fn visit_newtype_struct<D: Deserializer<'de>>(self, de: D) -> Result<V::Value, D::Error> {
        self.visitor.visit_newtype_struct(At::new(de, self.walk))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<V::Value, A::Error> {
        if let Place::Along(below @ Step::Field(_)) = self.walk.place() {
            return Err(self.walk.refuse(KeyPathError::NothingInside {
                parent: self.walk.here(),
                what: "a list",
                below,
            }));
        }
        self.visitor.visit_seq(Elements {
            seq,
            walk: self.walk,
            index: 0,
        })
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<V::Value, A::Error> {
        self.visitor.visit_map(Entries {
            map,
            walk: self.walk,
            current: None,
            seen: Vec::new(),
        })
    }

    fn visit_enum<A: EnumAccess<'de>>(self, data: A) -> Result<V::Value, A::Error> {
        self.visitor.visit_enum(Variant { data, walk: self.walk })
    }
}

/// A part's seed, read at the walk's path.
struct Part<'w, 'de, T> {
    seed: T,
    walk: &'w Walk<'de>,
}

impl<'de, T: DeserializeSeed<'de>> DeserializeSeed<'de> for Part<'_, 'de, T> {
    type Value = T::Value;

    fn deserialize<D: Deserializer<'de>>(self, de: D) -> Result<T::Value, D::Error> {
        self.seed.deserialize(At::new(de, self.walk))
    }
}

/// The elements of a list or tuple, each at `[n]`.
struct Elements<'w, 'de, A> {
    seq: A,
    walk: &'w Walk<'de>,
    index: usize,
}

impl<'de, A: SeqAccess<'de>> SeqAccess<'de> for Elements<'_, 'de, A> {
    type Error = A::Error;

    fn next_element_seed<T: DeserializeSeed<'de>>(&mut self, seed: T) -> Result<Option<T::Value>, A::Error> {
        let walk = self.walk;
        let index = self.index;
        self.index += 1;
        let element = walk.within(Step::Index(index), || self.seq.next_element_seed(Part { seed, walk }));
        if let (Ok(None), Place::Along(Step::Index(wanted))) = (&element, walk.place())
            && wanted >= index
        {
            return Err(walk.refuse(KeyPathError::NoElement {
                parent: walk.here(),
                index: wanted,
                len: index,
            }));
        }
        element
    }

    fn size_hint(&self) -> Option<usize> {
        self.seq.size_hint()
    }
}

/// The fields of a struct or entries of a map, each at its name.
struct Entries<'w, 'de, A> {
    map: A,
    walk: &'w Walk<'de>,
    /// The name of the entry whose value comes next.
    current: Option<String>,
    /// The names read so far.
    seen: Vec<String>,
}

impl<'de, A: MapAccess<'de>> MapAccess<'de> for Entries<'_, 'de, A> {
    type Error = A::Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(&mut self, seed: K) -> Result<Option<K::Value>, A::Error> {
        let walk = self.walk;
        let key = self.map.next_key_seed(Name { seed, walk });
        // An error just after a value (a decimal point where a comma should be) sits in the
        // field read last.
        let key = walk.noted_at(key, self.current.as_deref());
        match &key {
            Ok(Some(_)) => {
                self.current = walk.key.borrow_mut().take();
                self.seen.extend(self.current.clone());
            }
            Ok(None) => {
                if let Place::Along(Step::Field(field)) = walk.place()
                    && !self.seen.contains(&field)
                {
                    return Err(walk.refuse(KeyPathError::NoField {
                        parent: walk.here(),
                        field,
                        fields: std::mem::take(&mut self.seen),
                    }));
                }
            }
            Err(_) => {}
        }
        key
    }

    fn next_value_seed<T: DeserializeSeed<'de>>(&mut self, seed: T) -> Result<T::Value, A::Error> {
        let walk = self.walk;
        match self.current.clone() {
            Some(name) => walk.within(Step::Field(name), || self.map.next_value_seed(Part { seed, walk })),
            None => self.map.next_value_seed(seed),
        }
    }

    fn size_hint(&self) -> Option<usize> {
        self.map.size_hint()
    }
}

/// The seed of a map key, which keeps the key's name.
struct Name<'w, 'de, K> {
    seed: K,
    walk: &'w Walk<'de>,
}

impl<'de, K: DeserializeSeed<'de>> DeserializeSeed<'de> for Name<'_, 'de, K> {
    type Value = K::Value;

    fn deserialize<D: Deserializer<'de>>(self, de: D) -> Result<K::Value, D::Error> {
        *self.walk.key.borrow_mut() = None;
        self.seed.deserialize(NameOf { de, walk: self.walk })
    }
}

/// The deserializer of a map key, which passes every call on with a [`Naming`] visitor.
struct NameOf<'w, 'de, D> {
    de: D,
    walk: &'w Walk<'de>,
}

/// A call of [`NameOf`]: the same method with a [`Naming`] visitor.
macro_rules! named {
    ($self:ident, $visitor:ident, $method:ident($($argument:ident),*)) => {
        $self.de.$method($($argument,)* Naming { visitor: $visitor, walk: $self.walk })
    };
}

impl<'de, D: Deserializer<'de>> Deserializer<'de> for NameOf<'_, 'de, D> {
    type Error = D::Error;

    forwarded_methods!(named);

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, D::Error> {
        named!(self, visitor, deserialize_struct(name, fields))
    }
}

/// The visitor of a map key, which keeps the key's name when it is text.
struct Naming<'w, 'de, V> {
    visitor: V,
    walk: &'w Walk<'de>,
}

impl<'de, V> Naming<'_, 'de, V> {
    fn name(&self, name: &str) {
        *self.walk.key.borrow_mut() = Some(name.to_string());
    }
}

/// A visit of [`Naming`] passed on unchanged.
macro_rules! passed {
    ($self:ident, $method:ident, $v:ident, $what:literal) => {
        $self.visitor.$method($v)
    };
}

impl<'de, V: Visitor<'de>> Visitor<'de> for Naming<'_, 'de, V> {
    type Value = V::Value;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        self.visitor.expecting(f)
    }

    leaf_visit_methods!(passed);

    fn visit_str<E: de::Error>(self, v: &str) -> Result<V::Value, E> {
        self.name(v);
        self.visitor.visit_str(v)
    }

    fn visit_borrowed_str<E: de::Error>(self, v: &'de str) -> Result<V::Value, E> {
        self.name(v);
        self.visitor.visit_borrowed_str(v)
    }

    fn visit_string<E: de::Error>(self, v: String) -> Result<V::Value, E> {
        self.name(&v);
        self.visitor.visit_string(v)
    }

    fn visit_unit<E: de::Error>(self) -> Result<V::Value, E> {
        self.visitor.visit_unit()
    }

    fn visit_none<E: de::Error>(self) -> Result<V::Value, E> {
        self.visitor.visit_none()
    }

    fn visit_some<D: Deserializer<'de>>(self, de: D) -> Result<V::Value, D::Error> {
        self.visitor.visit_some(de)
    }

    fn visit_newtype_struct<D: Deserializer<'de>>(self, de: D) -> Result<V::Value, D::Error> {
        self.visitor.visit_newtype_struct(de)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<V::Value, A::Error> {
        self.visitor.visit_seq(seq)
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<V::Value, A::Error> {
        self.visitor.visit_map(map)
    }

    fn visit_enum<A: EnumAccess<'de>>(self, data: A) -> Result<V::Value, A::Error> {
        self.visitor.visit_enum(data)
    }
}

/// An enum's variant and its content, which is at the enum's own path.
struct Variant<'w, 'de, A> {
    data: A,
    walk: &'w Walk<'de>,
}

impl<'w, 'de, A: EnumAccess<'de>> EnumAccess<'de> for Variant<'w, 'de, A> {
    type Error = A::Error;
    type Variant = Content<'w, 'de, A::Variant>;

    fn variant_seed<T: DeserializeSeed<'de>>(self, seed: T) -> Result<(T::Value, Self::Variant), A::Error> {
        let (variant, content) = self.data.variant_seed(seed)?;
        Ok((variant, Content { content, walk: self.walk }))
    }
}

/// The content of an enum variant.
struct Content<'w, 'de, A> {
    content: A,
    walk: &'w Walk<'de>,
}

impl<'de, A: VariantAccess<'de>> VariantAccess<'de> for Content<'_, 'de, A> {
    type Error = A::Error;

    fn unit_variant(self) -> Result<(), A::Error> {
        self.walk.leaf("a variant without fields")?;
        self.content.unit_variant()
    }

    fn newtype_variant_seed<T: DeserializeSeed<'de>>(self, seed: T) -> Result<T::Value, A::Error> {
        self.content.newtype_variant_seed(Part { seed, walk: self.walk })
    }

    fn tuple_variant<V: Visitor<'de>>(self, len: usize, visitor: V) -> Result<V::Value, A::Error> {
        self.content.tuple_variant(len, Track { visitor, walk: self.walk })
    }

    fn struct_variant<V: Visitor<'de>>(self, fields: &'static [&'static str], visitor: V) -> Result<V::Value, A::Error> {
        self.walk.has_field(fields)?;
        self.content.struct_variant(fields, Track { visitor, walk: self.walk })
    }
}
