# expect: the suite file is empty
