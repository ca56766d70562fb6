# A class identifier and the detector's score for it.

string class_id
float64 score
