pub mod adding_doubling;
