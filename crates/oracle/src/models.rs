//! Named model families shared by the oracle's tests, its timing example and the peer
//! comparison script: the transfer line of issue 2, built once in [`des::families`].

pub use des::families::transfer_line;
