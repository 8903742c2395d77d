"""The differential programs: each is (name, clauses, queries), run here and in SWI-Prolog."""

NREV = """
(<- (app () ?l ?l))
(<- (app (?h . ?t) ?l (?h . ?r)) (app ?t ?l ?r))
(<- (nrev () ()))
(<- (nrev (?h . ?t) ?r) (nrev ?t ?rt) (app ?rt (?h) ?r))
"""

FAMILY = """
(<- (parent tom bob)) (<- (parent tom liz)) (<- (parent bob ann))
(<- (parent bob pat)) (<- (parent pat jim))
(<- (ancestor ?x ?y) (parent ?x ?y))
(<- (ancestor ?x ?y) (parent ?x ?z) (ancestor ?z ?y))
"""

PROGRAMS = [
    ("facts", FAMILY, ["(parent ?x ?y)", "(parent tom ?c)", "(parent ?p ann)", "(parent ann ?x)"]),
    ("recursion", FAMILY, ["(ancestor tom ?d)", "(ancestor ?a jim)", "(ancestor ?a ?d)"]),
    ("append-modes", "", ["(append ?x ?y (1 2 3))", "(append (1 2) (3) ?z)", "(append ?x (3) (1 2 3))",
                          "(append (1 . ?t) (9) (1 2 9))", "(append ?x ?y ?z)"]),
    ("member-modes", "", ["(member ?x (a b c))", "(member b (a b c))", "(member ?x ())",
                          "(member (?k . ?v) ((1 . a) (2 . b)))", "(member a ?l)"]),
    ("length-modes", "", ["(length (a b c) ?n)", "(length ?l 3)", "(length (a . ?t) 3)",
                          "(length ?l ?n)", "(length (a b) 5)", "(length () ?n)"]),
    ("nrev", NREV, ["(nrev (1 2 3 4 5 6 7 8 9 10) ?r)", "(nrev () ?r)"]),
    ("cut-first-clause", """
(<- (max ?x ?y ?x) (>= ?x ?y) (cut))
(<- (max ?x ?y ?y))
""", ["(max 3 2 ?m)", "(max 2 3 ?m)", "(max 3 3 ?m)"]),
    ("cut-middle", """
(<- (p 1)) (<- (p 2)) (<- (p 3))
(<- (q ?x ?y) (p ?x) (cut) (p ?y))
(<- (q 9 9))
""", ["(q ?x ?y)", "(q 9 ?y)"]),
    ("cut-end", """
(<- (p 1)) (<- (p 2))
(<- (first ?x) (p ?x) (cut))
(<- (first 0))
(<- (r ?x) (first ?x))
(<- (r 5))
""", ["(first ?x)", "(r ?x)"]),
    ("cut-alone", """
(<- (t a) (cut)) (<- (t b)) (<- (u ?x) (t ?x)) (<- (u c))
""", ["(t ?x)", "(u ?x)", "(t b)"]),
    ("cut-in-not", """
(<- (p 1)) (<- (p 2))
(<- (s ?x) (p ?x) (not (and (cut) (fail))))
""", ["(s ?x)", "(not (and (cut) (fail)))", "(and (p ?x) (not (and (cut) (== ?x 3))))"]),
    ("cut-in-findall", """
(<- (p 1)) (<- (p 2)) (<- (p 3))
(<- (f ?l) (findall ?y (and (p ?y) (cut)) ?l))
(<- (g ?x ?l) (p ?x) (findall ?y (and (member ?y (a b)) (cut)) ?l))
""", ["(f ?l)", "(g ?x ?l)", "(findall ?y (and (member ?y (a b)) (cut)) ?l)"]),
    ("cut-in-call", """
(<- (p 1)) (<- (p 2))
(<- (c ?x ?y) (p ?x) (call (and (p ?y) (cut))))
(<- (d ?x) (call (cut)) (p ?x))
(<- (e ?x ?g) (== ?g (and (p ?x) (cut))) (call ?g))
(<- (e 7 ?_))
""", ["(c ?x ?y)", "(d ?x)", "(e ?x ?g)"]),
    ("cut-in-once", """
(<- (p 1)) (<- (p 2))
(<- (o ?x ?y) (p ?x) (once (and (p ?y) (cut))))
(<- (o2 ?x) (once (or (and (p ?x) (cut)) (== ?x 9))))
""", ["(o ?x ?y)", "(o2 ?x)", "(once (member ?x (a b c)))"]),
    ("cut-in-condition", """
(<- (p 1)) (<- (p 2))
(<- (c ?x ?r) (-> (and (p ?x) (cut)) (== ?r yes) (== ?r no)))
(<- (c 5 five))
""", ["(c ?x ?r)", "(-> (and (member ?x (a b)) (cut)) (== ?y ?x))"]),
    ("cut-in-then", """
(<- (p 1)) (<- (p 2))
(<- (t ?x ?y) (p ?x) (-> true (and (p ?y) (cut)) fail))
(<- (t 9 9))
""", ["(t ?x ?y)"]),
    ("cut-in-else", """
(<- (p 1)) (<- (p 2))
(<- (e ?x ?y) (p ?x) (-> fail true (and (p ?y) (cut))))
(<- (e 9 9))
""", ["(e ?x ?y)"]),
    ("cut-in-or", """
(<- (p 1)) (<- (p 2)) (<- (p 3))
(<- (o ?x) (or (and (p ?x) (> ?x 1) (cut)) (== ?x 0)))
(<- (o 10))
(<- (o2 ?x) (or (== ?x a) (and (cut) (fail)) (== ?x b)))
(<- (o2 c))
""", ["(o ?x)", "(o2 ?x)"]),
    ("cut-in-bagof-setof", """
(<- (p 3 a)) (<- (p 1 b)) (<- (p 2 a))
(<- (b ?l) (bagof ?x (and (p ?x ?_) (cut)) ?l))
(<- (s ?k ?l) (setof ?x (and (p ?x ?k) (cut)) ?l))
""", ["(b ?l)", "(s ?k ?l)"]),
    ("cut-in-forall", """
(<- (p 1)) (<- (p 2))
(<- (all-small) (forall (and (p ?x) (cut)) (< ?x 2)))
(<- (all-small2) (forall (p ?x) (< ?x 2)))
""", ["(all-small)", "(all-small2)", "(forall (member ?x (1 2)) (and (> ?x 0) (cut)))"]),
    ("negation", """
(<- (p 1)) (<- (p 2)) (<- (q 2))
(<- (only-p ?x) (p ?x) (not (q ?x)))
""", ["(only-p ?x)", "(not (p 3))", "(not (not (p ?x)))", "(and (not (not (== ?x 1))) (== ?x 2))",
      "(thnot (q 1))"]),
    ("if-then-else", """
(<- (sign ?x ?s) (-> (< ?x 0) (== ?s neg) (-> (== ?x 0) (== ?s zero) (== ?s pos))))
(<- (p 1)) (<- (p 2))
""", ["(sign -5 ?s)", "(sign 0 ?s)", "(sign 7 ?s)", "(-> (p ?x) (p ?y))", "(-> (p 3) true)",
      "(-> (p ?x) (== ?y ?x) (== ?y none))", "(-> fail true (p ?z))"]),
    ("disjunction", "(<- (p 1)) (<- (p 2))", [
        "(or (p ?x) (== ?x 3))", "(or (== ?x a) (== ?x b) (== ?x c))",
        "(or (and (p ?x) (> ?x 1)) (== ?x z))", "(or)", "(and)"]),
    ("dotted-tails", "(<- (split (?a ?b . ?rest) ?a ?b ?rest))", [
        "(split (1 2 3 4) ?a ?b ?r)", "(split (1 2) ?a ?b ?r)", "(split (1) ?a ?b ?r)",
        "(== (?h . ?t) (1 2 3))", "(== (1 2 . ?t) (1 2 3 4))", "(== (1 . 2) (?a . ?b))",
        "(== (?x ?y . ?z) (a b))"]),
    ("tails-in-heads", """
(<- (last (?x) ?x))
(<- (last (?_ . ?t) ?x) (last ?t ?x))
(<- (pairs () ()))
(<- (pairs ((?k . ?v) . ?t) (?k . ?ks)) (pairs ?t ?ks))
""", ["(last (1 2 3) ?x)", "(pairs ((a . 1) (b . 2)) ?ks)", "(last ?l 3)"]),
    ("findall", "(<- (p 1 a)) (<- (p 2 b)) (<- (p 3 a))", [
        "(findall ?x (p ?x ?_) ?l)", "(findall ?x (p ?x c) ?l)", "(findall (?y ?x) (p ?x ?y) ?l)",
        "(findall ?l (findall ?x (p ?x ?y) ?l) ?ls)", "(findall ?x (member ?x (1 2)) (1 ?z))",
        "(findall ?x (p ?x a) (1))"]),
    ("bagof", "(<- (p 1 a)) (<- (p 2 b)) (<- (p 3 a)) (<- (p 4 c))", [
        "(bagof ?x (p ?x ?y) ?l)", "(bagof ?x (^ ?y (p ?x ?y)) ?l)", "(bagof ?x (p ?x z) ?l)",
        "(bagof ?y (p 2 ?y) ?l)", "(bagof (?x . ?y) (p ?x ?y) ?l)"]),
    ("setof", "(<- (age peter 7)) (<- (age ann 11)) (<- (age pat 8)) (<- (age tom 5)) (<- (age mike 11))", [
        "(setof ?n (^ ?a (age ?n ?a)) ?l)", "(setof (?a ?n) (age ?n ?a) ?l)", "(setof ?n (age ?n ?a) ?l)",
        "(setof ?x (member ?x (c a b a c)) ?l)", "(setof ?x (member ?x ()) ?l)"]),
    ("standard-order", "", [
        "(setof ?x (member ?x (b 2 a 1.0 (x) (a b) (a) () 1 \"s\" 0.5)) ?l)",
        "(setof ?x (member ?x ((b . 1) (a . 2) (a . 1) (a 1) (a))) ?l)",
        "(setof ?x (member ?x (-1 3 2.5 -0.5 10)) ?l)"]),
    ("forall", "(<- (p 1)) (<- (p 2)) (<- (p 3))", [
        "(forall (p ?x) (> ?x 0))", "(forall (p ?x) (> ?x 1))", "(forall (p ?x) (p ?x))",
        "(forall (fail) (fail))", "(and (forall (p ?x) (== ?x ?x)) (== ?x 7))"]),
    ("between", "", ["(between 1 5 ?x)", "(between 3 3 ?x)", "(between 5 1 ?x)", "(between 1 10 4)",
                     "(findall ?x (between 1 1000 ?x) ?l)"]),
    ("arithmetic", "", [
        "(lisp-fun + 1 2 ?x)", "(lisp-fun - 10 4 ?x)", "(lisp-fun * 6 7 ?x)", "(lisp-fun / 7 2 ?x)",
        "(lisp-fun / 6 3 ?x)", "(lisp-fun abs -5 ?x)", "(lisp-fun sqrt 16 ?x)", "(lisp-fun min 3 8 ?x)",
        "(lisp-fun max 3 8 ?x)", "(lisp-fun + 1.5 2 ?x)", "(lisp-fun - 5 ?x)", "(lisp-fun + 1 2 3)",
        "(lisp-fun * 2 3 6)"]),
    ("comparison", "", [
        "(< 1 2)", "(< 2 1)", "(> 2.5 2)", "(<= 2 2)", "(>= 1 2)", "(<= 1.0 1)", "(< ?x 1)",
        "(< a 1)"]),
    ("bound-ground", "", [
        "(bound ?x)", "(bound a)", "(bound (?x))", "(ground (a ?x))", "(ground (a (b)))",
        "(and (== ?x 1) (bound ?x))", "(and (bound ?x) (== ?x 1))"]),
    ("call-n", "(<- (p 1 a)) (<- (p 2 b)) (<- (add ?x ?y ?z) (lisp-fun + ?x ?y ?z))", [
        "(call (p ?x) ?y)", "(call p ?x b)", "(call (add 1) 2 ?z)", "(call (member ?x) (1 2))",
        "(and (== ?g (p ?x ?y)) (call ?g))", "(call (or (p 1 ?y) (p 2 ?y)))"]),
    ("goals-as-data", "(<- (p 1)) (<- (p 2)) (<- (run ?g) ?g)", [
        "(run (p ?x))", "(run (and (p ?x) (cut)))", "(findall ?x (run (or (p ?x) (== ?x 3))) ?l)",
        "(run (-> (p ?x) (== ?y ?x) (== ?y 0)))", "(run (not (p 3)))"]),
    ("count-deep", """
(<- (count ?n ?n))
(<- (count ?i ?n) (< ?i ?n) (lisp-fun + ?i 1 ?j) (count ?j ?n))
(<- (len () 0))
(<- (len (?_ . ?t) ?n) (len ?t ?m) (lisp-fun + ?m 1 ?n))
(<- (mk 0 ()))
(<- (mk ?n (?n . ?t)) (> ?n 0) (lisp-fun - ?n 1 ?m) (mk ?m ?t))
(<- (deep ?n ?len) (mk ?n ?l) (len ?l ?len))
""", ["(once (count 0 100000))", "(once (deep 100000 ?n))"]),
    ("errors", "(<- (p 1))", ["(undefined-pred 1)", "(and (p ?x) (missing ?x))", "(< ?x 1)",
                              "(or (p ?x) (no-such-thing))", "(and (fail) (no-such-thing))",
                              "(lisp-fun + a 1 ?x)"]),
    ("dynamic", "(dynamic visited/1) (<- (p 1))", ["(visited ?x)", "(or (visited ?x) (p ?x))",
                                                  "(not (visited 1))"]),
    ("indexing", """
(<- (k 1 int)) (<- (k 1.0 float)) (<- (k a sym)) (<- (k (a) list)) (<- (k () nil))
(<- (k ?x any)) (<- (k \"a\" str)) (<- (k (b . c) pair))
""", ["(k 1 ?t)", "(k 1.0 ?t)", "(k a ?t)", "(k () ?t)", "(k (a) ?t)", "(k (b . c) ?t)",
      "(k \"a\" ?t)", "(k zz ?t)", "(k ?x ?t)", "(k 2 ?t)"]),
    ("generator", "(<- (nat 0)) (<- (nat ?n) (nat ?m) (lisp-fun + ?m 1 ?n))", [
        "(nat ?x)", "(and (nat ?x) (> ?x 5))", "(and (nat ?x) (> ?x 3) (cut))"]),
    ("hanoi", """
(<- (hanoi 0 ?_ ?_ ?_ ()))
(<- (hanoi ?n ?a ?b ?c ?moves) (> ?n 0) (lisp-fun - ?n 1 ?m)
    (hanoi ?m ?a ?c ?b ?m1) (hanoi ?m ?c ?b ?a ?m2) (append ?m1 ((?a ?b) . ?m2) ?moves))
""", ["(hanoi 3 l r c ?m)", "(and (hanoi 10 l r c ?m) (length ?m ?n))"]),
    ("quicksort", """
(<- (partition () ?_ () ()))
(<- (partition (?x . ?xs) ?p (?x . ?l) ?g) (<= ?x ?p) (cut) (partition ?xs ?p ?l ?g))
(<- (partition (?x . ?xs) ?p ?l (?x . ?g)) (partition ?xs ?p ?l ?g))
(<- (qsort () ()))
(<- (qsort (?p . ?xs) ?s) (partition ?xs ?p ?l ?g) (qsort ?l ?sl) (qsort ?g ?sg) (append ?sl (?p . ?sg) ?s))
""", ["(qsort (3 1 4 1 5 9 2 6 5 3 5) ?s)", "(qsort () ?s)"]),
    ("permutations", """
(<- (select ?x (?x . ?t) ?t))
(<- (select ?x (?h . ?t) (?h . ?r)) (select ?x ?t ?r))
(<- (perm () ()))
(<- (perm ?l (?x . ?p)) (select ?x ?l ?r) (perm ?r ?p))
""", ["(perm (1 2 3) ?p)", "(select ?x (a b c) ?r)", "(findall ?p (perm (1 2 3 4) ?p) ?ps)"]),
    ("queens", """
(<- (select ?x (?x . ?t) ?t))
(<- (select ?x (?h . ?t) (?h . ?r)) (select ?x ?t ?r))
(<- (queens ?n ?qs) (numlist 1 ?n ?ns) (place ?ns () ?qs))
(<- (numlist ?n ?n (?n)) (cut))
(<- (numlist ?a ?b (?a . ?t)) (lisp-fun + ?a 1 ?a1) (numlist ?a1 ?b ?t))
(<- (place () ?qs ?qs))
(<- (place ?un ?safe ?qs) (select ?q ?un ?r) (not (attacks ?q ?safe 1)) (place ?r (?q . ?safe) ?qs))
(<- (attacks ?q (?q1 . ?_) ?d) (lisp-fun + ?q1 ?d ?x) (== ?q ?x))
(<- (attacks ?q (?q1 . ?_) ?d) (lisp-fun - ?q1 ?d ?x) (== ?q ?x))
(<- (attacks ?q (?_ . ?qs) ?d) (lisp-fun + ?d 1 ?d1) (attacks ?q ?qs ?d1))
""", ["(queens 6 ?qs)", "(findall ?q (queens 5 ?q) ?all)"]),
    ("peano", """
(<- (add z ?y ?y))
(<- (add (s ?x) ?y (s ?z)) (add ?x ?y ?z))
""", ["(add (s (s z)) (s z) ?r)", "(add ?x ?y (s (s z)))", "(add ?x (s z) (s (s (s z))))"]),
    ("graph-paths", """
(<- (edge a b)) (<- (edge b c)) (<- (edge c a)) (<- (edge c d))
(<- (path ?x ?y ?p) (path ?x ?y (?x) ?q) (nrev-acc ?q () ?p))
(<- (path ?x ?x ?v ?v))
(<- (path ?x ?y ?v ?p) (edge ?x ?z) (not (member ?z ?v)) (path ?z ?y (?z . ?v) ?p))
(<- (nrev-acc () ?a ?a))
(<- (nrev-acc (?h . ?t) ?a ?r) (nrev-acc ?t (?h . ?a) ?r))
""", ["(path a d ?p)", "(path a ?y ?p)", "(setof ?y (^ ?p (path b ?y ?p)) ?ys)"]),
    ("once-ignore", "(<- (p 1)) (<- (p 2))", [
        "(once (p ?x))", "(once (p 3))", "(ignore (p 3))", "(ignore (p ?x))", "(and (once (p ?x)) (p ?y))"]),
    ("strings-numbers", "(<- (name-of 1 \"one\")) (<- (name-of 2 \"two\")) (<- (val 2.5)) (<- (val -3))", [
        "(name-of ?n ?s)", "(name-of ?n \"two\")", "(val ?x)", "(and (val ?x) (< ?x 0))",
        "(== \"a\" \"a\")", "(== \"a\" a)"]),
    ("length-errors", "", ["(length a ?n)", "(length ?l -1)", "(length (a b) x)", "(length ?l ?l)",
                           "(length (a . ?t) ?t)", "(length (?n . ?t) ?n)"]),
    ("nested-control", """
(<- (p 1)) (<- (p 2)) (<- (p 3))
(<- (odd-ish ?x) (p ?x) (-> (== ?x 2) fail true))
(<- (classify ?x ?c) (p ?x) (or (and (== ?x 1) (== ?c one) (cut)) (== ?c many)))
""", ["(odd-ish ?x)", "(classify ?x ?c)", "(and (p ?x) (not (and (p ?y) (> ?y ?x))))",
      "(findall (?x ?y) (and (p ?x) (-> (> ?x 1) (p ?y) (== ?y none))) ?l)"]),
    ("bagof-setof-free-variables", """
(<- (q 1 ?a ?a)) (<- (q 2 ?b ?c)) (<- (q 3 x ?d)) (<- (q 4 ?e ?e)) (<- (q 5 x y))
(<- (r 1 a)) (<- (r 2 ?v)) (<- (r 3 ?v)) (<- (r 4 b))
""", [
        "(setof ?k (member ?k (?a ?b ?a)) ?l)", "(bagof ?k (member ?k (?a ?b ?a)) ?l)",
        "(bagof ?x (member (?x . ?y) ((1 . ?p) (2 . ?q) (3 . ?p))) ?l)",
        "(setof (?x . ?z) (member (?x . ?y) ((1 . ?p) (2 . ?q) (3 . ?p) (0 . a))) ?l)",
        "(bagof ?x (member (?x ?y ?z) ((1 ?p ?p) (2 ?q ?r) (3 ?s ?s) (4 a ?t))) ?l)",
        "(bagof ?n (q ?n ?u ?w) ?l)", "(setof ?n (q ?n ?u ?w) ?l)", "(bagof ?n (^ ?u (q ?n ?u ?w)) ?l)",
        "(setof ?n (^ ?u (^ ?w (q ?n ?u ?w))) ?l)", "(bagof (?n ?u) (q ?n ?u ?w) ?l)",
        "(setof ?w (^ ?n (q ?n ?u ?w)) ?l)", "(bagof ?n (r ?n ?v) ?l)", "(setof ?v (r ?n ?v) ?l)",
        "(setof ?v (^ ?n (r ?n ?v)) ?l)", "(bagof ?k (member ?k (?a b ?a c)) ?l)",
        "(and (== ?a 1) (bagof ?k (member ?k (?a ?b ?a)) ?l))",
        "(bagof ?k (^ (?a ?b) (member ?k (?a ?b ?a))) ?l)"]),
]
