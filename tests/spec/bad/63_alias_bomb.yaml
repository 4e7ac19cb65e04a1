# expect: expands to more than 200000 values
mcflow: 1
description: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]
x0: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a]
x1: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b]
x2: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c]
x3: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d]
x4: &f [*e,*e,*e,*e,*e,*e,*e,*e,*e]
x5: &g [*f,*f,*f,*f,*f,*f,*f,*f,*f]
x6: &h [*g,*g,*g,*g,*g,*g,*g,*g,*g]
x7: &i [*h,*h,*h,*h,*h,*h,*h,*h,*h]
nodes:
  source: {op: solid, params: {color: *i}}
