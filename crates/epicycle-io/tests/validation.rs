//! Validation against published tables and closed forms, named after their sources.

mod validation {
    mod carrier_rotation;
    mod cooley_parker_2012;
    mod forced_response;
    mod lin_parker_1999;
    mod paper_table2;
    mod paper_table3;
}
